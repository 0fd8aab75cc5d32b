//! The loader thread: reads or synthesises height maps, levels them, computes their roughness and
//! builds their 3D mesh, and parses measured-curve CSV files, so the UI thread never touches a file.

use super::measured::{parse_measured_csv, MeasuredCurve};
use super::mesh::{build_mesh, MeshData};
use super::state::SurfaceSource;
use crate::formats::{load, ReadOptions};
use crate::roughness::{roughness_report, RoughnessReport};
use crate::study::MAGNIFICATIONS;
use crate::surface::synthesis::paper;
use crate::surface::{HeightMap, Levelling};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

/// A surface ready to trace and draw.
#[derive(Debug, Clone)]
pub struct LoadedSurface {
    /// The levelled map the tracer uses.
    pub map: Arc<HeightMap>,
    /// Roughness of the levelled map, or why it could not be computed.
    pub roughness: Result<RoughnessReport, String>,
    pub mesh: Option<Arc<MeshData>>,
    /// One line describing the map: points, spacing, instrument.
    pub description: String,
    pub synthetic: bool,
    pub warnings: Vec<String>,
}

/// What the loader is asked to do.
#[derive(Debug, Clone)]
pub enum LoadRequest {
    Surface {
        slot: u64,
        source: SurfaceSource,
        levelling: Levelling,
    },
    Curve {
        slot: u64,
        path: PathBuf,
    },
}

/// What the loader answers.
#[derive(Debug)]
pub enum LoadMessage {
    Surface {
        slot: u64,
        result: Result<Arc<LoadedSurface>, String>,
    },
    Curve {
        slot: u64,
        result: Result<MeasuredCurve, String>,
    },
}

static MESH_IDS: AtomicU64 = AtomicU64::new(1);

/// Loads one surface (runs on the loader thread; public for headless use and tests).
pub fn load_surface(source: &SurfaceSource, levelling: Levelling) -> Result<LoadedSurface, String> {
    let raw = match source {
        SurfaceSource::Synthetic {
            grade,
            magnification,
            nx,
            ny,
            seed,
        } => {
            let objective = MAGNIFICATIONS
                .get(*magnification)
                .ok_or_else(|| format!("no objective number {magnification}"))?;
            paper(*grade, objective, *nx, *ny, *seed).map_err(|e| e.to_string())?
        }
        SurfaceSource::File(path) => {
            load(path, &ReadOptions::default()).map_err(|e| format!("{}: {e}", path.display()))?
        }
    };
    let map = raw
        .apply_levelling(levelling)
        .map_err(|e| format!("{}: levelling failed: {e}", source.label()))?;
    let roughness = roughness_report(&map).map_err(|e| e.to_string());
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
        description,
        map: Arc::new(map),
        roughness,
        mesh,
    })
}

/// Handle of the loader thread.
pub struct Loader {
    requests: Sender<LoadRequest>,
    messages: Receiver<LoadMessage>,
    pending: Arc<AtomicUsize>,
}

impl Loader {
    /// Starts the thread; `repaint` is called after each answer.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (request_sender, request_receiver) = channel::<LoadRequest>();
        let (message_sender, message_receiver) = channel();
        let pending = Arc::new(AtomicUsize::new(0));
        let pending_thread = pending.clone();
        std::thread::Builder::new()
            .name("gonio-loader".into())
            .spawn(move || {
                while let Ok(request) = request_receiver.recv() {
                    let message = match request {
                        LoadRequest::Surface {
                            slot,
                            source,
                            levelling,
                        } => LoadMessage::Surface {
                            slot,
                            result: load_surface(&source, levelling).map(Arc::new),
                        },
                        LoadRequest::Curve { slot, path } => LoadMessage::Curve {
                            slot,
                            result: std::fs::read_to_string(&path)
                                .map_err(|e| format!("{}: {e}", path.display()))
                                .and_then(|text| {
                                    parse_measured_csv(&text)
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
        })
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
