//! The loader thread: reads or synthesises height maps, levels them, computes their roughness (with
//! the ACF and PSD curves), builds the tracer's heightfield and the 3D mesh, and parses
//! measured-curve CSV files, so the UI thread never touches a file. Each stage is reported as it
//! starts, for the progress bar.

use super::mesh::{build_mesh, MeshData};
use super::spectra::{surface_spectra, SurfaceSpectra};
use super::state::SurfaceSource;
use crate::formats::{load_channels, ChannelInfo, ReadOptions};
use crate::formats::{read_measured_curves, MeasuredCsvOptions, MeasuredCurve};
use crate::roughness::{roughness_report, RoughnessReport};
use crate::surface::{HeightMap, Levelling};
use crate::trace::{EdgeMode, Heightfield};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};

/// A surface ready to trace and draw.
#[derive(Debug, Clone)]
pub struct LoadedSurface {
    /// The levelled map the tracer uses.
    pub map: Arc<HeightMap>,
    /// Roughness of the levelled map, or why it could not be computed.
    pub roughness: Result<RoughnessReport, String>,
    /// ACF and PSD curves of the levelled map, or why they could not be computed.
    pub spectra: Result<SurfaceSpectra, String>,
    /// The tracer's heightfield, built here for the edge mode of the request (the worker builds
    /// another one if the edge mode changes).
    pub field: Option<Arc<Heightfield>>,
    pub mesh: Option<Arc<MeshData>>,
    /// One line describing the map: points, spacing, instrument.
    pub description: String,
    pub synthetic: bool,
    pub warnings: Vec<String>,
    /// The file's channels when it holds several (empty otherwise), and the one read.
    pub channels: Vec<ChannelInfo>,
    pub channel: Option<String>,
}

/// What the loader is asked to do.
#[derive(Debug, Clone)]
pub enum LoadRequest {
    Surface {
        slot: u64,
        source: SurfaceSource,
        levelling: Levelling,
        edges: EdgeMode,
    },
    Curve {
        slot: u64,
        path: PathBuf,
    },
}

/// The stages of loading a surface, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadStage {
    /// Reading the file (or synthesising the grade).
    Reading,
    Levelling,
    /// Roughness parameters, ACF and PSD.
    Roughness,
    /// The tracer's maximum-mipmap heightfield.
    Heightfield,
    /// The 3D view's mesh.
    Mesh,
}

impl LoadStage {
    /// Every stage in order.
    pub const ALL: [LoadStage; 5] = [
        LoadStage::Reading,
        LoadStage::Levelling,
        LoadStage::Roughness,
        LoadStage::Heightfield,
        LoadStage::Mesh,
    ];

    /// Number of stages done before this one starts.
    pub fn index(self) -> usize {
        LoadStage::ALL.iter().position(|s| *s == self).unwrap_or(0)
    }

    /// Fraction of the stages done when this one starts.
    pub fn fraction_done(self) -> f32 {
        self.index() as f32 / LoadStage::ALL.len() as f32
    }

    /// What the progress bar says.
    pub fn describe(self, synthetic: bool) -> &'static str {
        match self {
            LoadStage::Reading if synthetic => "synthesising",
            LoadStage::Reading => "reading the file",
            LoadStage::Levelling => "levelling",
            LoadStage::Roughness => "roughness, ACF and PSD",
            LoadStage::Heightfield => "building the heightfield",
            LoadStage::Mesh => "building the 3D mesh",
        }
    }
}

/// Where a surface's load has got to.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadProgress {
    /// The stage now running.
    pub stage: LoadStage,
    /// The file name (or the synthetic grade's label).
    pub name: String,
    pub synthetic: bool,
}

impl LoadProgress {
    /// Fraction of the stages done.
    pub fn fraction(&self) -> f32 {
        self.stage.fraction_done()
    }

    /// "name: stage (k/n)".
    pub fn text(&self) -> String {
        format!(
            "{}: {} ({}/{})",
            self.name,
            self.stage.describe(self.synthetic),
            self.stage.index() + 1,
            LoadStage::ALL.len()
        )
    }
}

/// What the loader answers.
#[derive(Debug)]
pub enum LoadMessage {
    /// A surface's load entered a new stage.
    Progress { slot: u64, progress: LoadProgress },
    Surface {
        slot: u64,
        result: Result<Arc<LoadedSurface>, String>,
    },
    Curve {
        slot: u64,
        /// Every curve of the file (at least one).
        result: Result<Vec<MeasuredCurve>, String>,
    },
}

static MESH_IDS: AtomicU64 = AtomicU64::new(1);

/// Loads one surface (runs on the loader thread; public for headless use and tests), calling
/// `progress` as each stage starts.
pub fn load_surface(
    source: &SurfaceSource,
    levelling: Levelling,
    edges: EdgeMode,
    progress: &mut dyn FnMut(LoadProgress),
) -> Result<LoadedSurface, String> {
    let synthetic = matches!(source, SurfaceSource::Synthetic { .. });
    let name = source.label();
    let mut report = |stage: LoadStage| {
        progress(LoadProgress {
            stage,
            name: name.clone(),
            synthetic,
        })
    };
    report(LoadStage::Reading);
    let raw = source.load_map()?;
    // The file's channels, for the channel picker (none listed for single-channel files).
    let channels = source
        .path()
        .and_then(|path| load_channels(path, &ReadOptions::default()).ok())
        .filter(|channels| channels.len() > 1)
        .unwrap_or_default();
    report(LoadStage::Levelling);
    let map = raw
        .apply_levelling(levelling)
        .map_err(|e| format!("{}: levelling failed: {e}", source.label()))?;
    report(LoadStage::Roughness);
    let roughness = roughness_report(&map).map_err(|e| e.to_string());
    let spectra = surface_spectra(&map);
    report(LoadStage::Heightfield);
    // A failure here is reported by the worker when it tries again.
    let field = Heightfield::new(&map, edges).ok().map(Arc::new);
    report(LoadStage::Mesh);
    let mesh = build_mesh(
        MESH_IDS.fetch_add(1, Ordering::Relaxed),
        map.nx(),
        map.ny(),
        map.dx(),
        map.dy(),
        map.heights(),
    )
    .map(Arc::new);
    let metadata = &map.metadata;
    let mut description = format!(
        "{} x {} points, spacing {}, field {}",
        map.nx(),
        map.ny(),
        crate::surface::format_length(map.dx()),
        crate::surface::format_length_pair(map.width(), map.height()),
    );
    if let Some(instrument) = &metadata.instrument {
        description.push_str(&format!(", {instrument}"));
    }
    if let Some(format) = &metadata.source_format {
        description.push_str(&format!(" ({format})"));
    }
    if map.has_masked_points() {
        description.push_str(&format!(", {:.1} % measured", 100.0 * map.valid_fraction()));
    }
    Ok(LoadedSurface {
        synthetic: metadata.synthetic,
        warnings: metadata.warnings.clone(),
        channels,
        channel: metadata.channel.clone(),
        description,
        map: Arc::new(map),
        roughness,
        spectra,
        field,
        mesh,
    })
}

/// Handle of the loader thread.
pub struct Loader {
    requests: Sender<LoadRequest>,
    messages: Receiver<LoadMessage>,
    pending: Arc<AtomicUsize>,
    /// While set (see [`Loader::step_stages`]), each stage of a surface's load waits after its
    /// progress report for one step from it.
    stage_steps: Arc<Mutex<Option<Receiver<()>>>>,
}

impl Loader {
    /// Starts the thread; `repaint` is called after each answer.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (request_sender, request_receiver) = channel::<LoadRequest>();
        let (message_sender, message_receiver) = channel();
        let pending = Arc::new(AtomicUsize::new(0));
        let pending_thread = pending.clone();
        let stage_steps: Arc<Mutex<Option<Receiver<()>>>> = Arc::default();
        let stage_steps_thread = stage_steps.clone();
        std::thread::Builder::new()
            .name("gonio-loader".into())
            .spawn(move || {
                while let Ok(request) = request_receiver.recv() {
                    let message = match request {
                        LoadRequest::Surface {
                            slot,
                            source,
                            levelling,
                            edges,
                        } => {
                            let mut progress = |progress: LoadProgress| {
                                let _ =
                                    message_sender.send(LoadMessage::Progress { slot, progress });
                                repaint();
                                // Waits for a step without holding the lock; the gate goes
                                // back unless a new one was set meanwhile, and goes away when
                                // its sender has (the loads run freely again).
                                let gate =
                                    stage_steps_thread.lock().ok().and_then(|mut g| g.take());
                                if let Some(steps) = gate {
                                    if steps.recv().is_ok() {
                                        if let Ok(mut g) = stage_steps_thread.lock() {
                                            g.get_or_insert(steps);
                                        }
                                    }
                                }
                            };
                            LoadMessage::Surface {
                                slot,
                                result: load_surface(&source, levelling, edges, &mut progress)
                                    .map(Arc::new),
                            }
                        }
                        LoadRequest::Curve { slot, path } => LoadMessage::Curve {
                            slot,
                            result: std::fs::read_to_string(&path)
                                .map_err(|e| format!("{}: {e}", path.display()))
                                .and_then(|text| {
                                    read_measured_curves(&text, &MeasuredCsvOptions::default())
                                        .map_err(|e| format!("{}: {e}", path.display()))
                                }),
                        },
                    };
                    pending_thread.fetch_sub(1, Ordering::SeqCst);
                    if message_sender.send(message).is_err() {
                        break;
                    }
                    repaint();
                }
            })?;
        Ok(Loader {
            requests: request_sender,
            messages: message_receiver,
            pending,
            stage_steps,
        })
    }

    /// Holds the loads at their stages, for tests that watch the progress bar: from now on each
    /// stage of a surface's load, once its progress report is sent, waits until the returned
    /// sender gives a step; dropping the sender lets the loads run freely again. (A frame then
    /// shows each stage however fast the machine is.)
    pub fn step_stages(&self) -> Sender<()> {
        let (step, steps) = channel();
        if let Ok(mut gate) = self.stage_steps.lock() {
            *gate = Some(steps);
        }
        step
    }

    /// Queues a request.
    pub fn request(&self, request: LoadRequest) {
        self.pending.fetch_add(1, Ordering::SeqCst);
        if self.requests.send(request).is_err() {
            self.pending.fetch_sub(1, Ordering::SeqCst);
        }
    }

    /// Answers received so far.
    pub fn poll(&self) -> Vec<LoadMessage> {
        self.messages.try_iter().collect()
    }

    /// Blocks for the next answer up to `timeout`.
    pub fn wait(&self, timeout: std::time::Duration) -> Option<LoadMessage> {
        self.messages.recv_timeout(timeout).ok()
    }

    /// Requests not yet answered.
    pub fn pending(&self) -> usize {
        self.pending.load(Ordering::SeqCst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::synthesis::PaperGrade;

    #[test]
    fn stages_are_reported_in_order_and_the_surface_comes_with_its_curves_and_field() {
        let source = SurfaceSource::Synthetic {
            grade: PaperGrade::Coated,
            magnification: 3,
            nx: 64,
            ny: 48,
            seed: 3,
        };
        let mut seen = Vec::new();
        let loaded = load_surface(&source, Levelling::Plane, EdgeMode::Clip, &mut |p| {
            seen.push(p)
        })
        .unwrap();
        let stages: Vec<LoadStage> = seen.iter().map(|p| p.stage).collect();
        assert_eq!(stages, LoadStage::ALL.to_vec());
        let fractions: Vec<f32> = seen.iter().map(|p| p.fraction()).collect();
        assert_eq!(fractions[0], 0.0);
        assert!(fractions.windows(2).all(|w| w[1] > w[0]));
        assert!(fractions[4] < 1.0);
        assert_eq!(seen[1].text(), "C x50 (synthetic, seed 3): levelling (2/5)");
        assert!(loaded.spectra.is_ok() && loaded.field.is_some() && loaded.mesh.is_some());
        assert_eq!(loaded.field.unwrap().edges(), EdgeMode::Clip);
    }
}
