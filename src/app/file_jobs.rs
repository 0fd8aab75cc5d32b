//! The file thread: scene files are read, and the scene, the indicatrix CSV and the plot PNG are
//! written here, so the UI thread never touches a file nor encodes an image. Jobs run one after the
//! other in the order they were queued (two saves to the same file land in order); each answers
//! with a [`FileOutcome`] the app turns into a notification.

use super::export::{brdf_csv_bytes, indicatrix_csv, save_plot_png, write_atomically};
use super::state::{parse_scene_file, scene_file_json, Scene, ViewSettings};
use crate::trace::TraceResult;
use eframe::egui;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

/// What the file thread is asked to do.
#[derive(Debug)]
pub enum FileJob {
    /// Read and parse a scene JSON file.
    ReadScene { path: PathBuf },
    /// Write the scene (with its display options) as JSON.
    SaveScene {
        path: PathBuf,
        scene: Box<Scene>,
        view: Box<ViewSettings>,
    },
    /// Write the indicatrices of the named surfaces as CSV.
    ExportIndicatrix {
        path: PathBuf,
        curves: Vec<(String, TraceResult)>,
    },
    /// Write the BRDF of one trace's exit hemisphere (lamp azimuth `phi_deg`) as CSV.
    ExportBrdf {
        path: PathBuf,
        result: Box<TraceResult>,
        phi_deg: f64,
    },
    /// Crop a window screenshot to `rect` (points) and write it as PNG.
    ExportPlotPng {
        path: PathBuf,
        image: Arc<egui::ColorImage>,
        rect: egui::Rect,
        pixels_per_point: f32,
    },
    /// Write a study's result: its tables as CSV, or its chart as PNG.
    ExportStudy {
        path: PathBuf,
        result: StudyResult,
        what: StudyExport,
    },
}

/// A finished study the app shows.
#[derive(Debug, Clone)]
pub enum StudyResult {
    Grades(Arc<crate::study::grade_study::StudyReport>),
    Representative(Arc<crate::study::representative::RepresentativeReport>),
}

/// Which file of a study to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyExport {
    /// Tables 2 and 3 (grade study) or the rows per window size (representative study).
    TablesCsv,
    /// The study's main chart: simulated against measured maxima (or the maxima per objective
    /// when nothing was measured), or the representative chart.
    ChartPng,
}

/// The bytes of one study export.
fn study_file(result: &StudyResult, what: StudyExport) -> Result<Vec<u8>, String> {
    use crate::study::study_chart::{representative_chart, study_charts, study_tables_csv};
    match (result, what) {
        (StudyResult::Grades(report), StudyExport::TablesCsv) => {
            study_tables_csv(report).map_err(|e| e.to_string())
        }
        (StudyResult::Grades(report), StudyExport::ChartPng) => study_charts(report)
            .map_err(|e| e.to_string())?
            .into_iter()
            .next()
            .map(|(_, bytes)| bytes)
            .ok_or_else(|| "the study has no chart".to_string()),
        (StudyResult::Representative(report), StudyExport::TablesCsv) => {
            let mut writer = csv::Writer::from_writer(Vec::new());
            for row in &report.windows {
                writer.serialize(row).map_err(|e| e.to_string())?;
            }
            writer.into_inner().map_err(|e| e.to_string())
        }
        (StudyResult::Representative(report), StudyExport::ChartPng) => {
            representative_chart(report).map_err(|e| e.to_string())
        }
    }
}

/// Which kind of file a [`FileOutcome::Written`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrittenKind {
    Scene,
    IndicatrixCsv,
    BrdfCsv,
    PlotPng,
    Study,
}

impl WrittenKind {
    /// The notification for a successful write of `path`.
    pub fn success_text(self, path: &std::path::Path) -> String {
        match self {
            WrittenKind::Scene => format!("saved scene {}", path.display()),
            WrittenKind::IndicatrixCsv => format!("exported {}", path.display()),
            WrittenKind::BrdfCsv => format!("exported the BRDF as {}", path.display()),
            WrittenKind::PlotPng => format!("saved the plot as {}", path.display()),
            WrittenKind::Study => format!("exported the study as {}", path.display()),
        }
    }

    /// The notification for a failed write.
    pub fn failure_text(self, error: &str) -> String {
        match self {
            WrittenKind::Scene => format!("cannot save the scene: {error}"),
            WrittenKind::IndicatrixCsv => format!("cannot export the indicatrix: {error}"),
            WrittenKind::BrdfCsv => format!("cannot export the BRDF: {error}"),
            WrittenKind::PlotPng => format!("cannot export the plot: {error}"),
            WrittenKind::Study => format!("cannot export the study: {error}"),
        }
    }
}

/// A parsed scene file: the scene and, when the file has them, its display options.
pub type ParsedScene = (Scene, Option<ViewSettings>);

/// What the file thread answers.
#[derive(Debug)]
pub enum FileOutcome {
    SceneRead {
        path: PathBuf,
        result: Result<Box<ParsedScene>, String>,
    },
    Written {
        path: PathBuf,
        kind: WrittenKind,
        result: Result<(), String>,
    },
}

/// Runs one job (on the file thread; public for headless use and tests).
pub fn run_file_job(job: FileJob) -> FileOutcome {
    match job {
        FileJob::ReadScene { path } => {
            let result = std::fs::read_to_string(&path)
                .map_err(|e| e.to_string())
                .and_then(|text| parse_scene_file(&text))
                .map(Box::new);
            FileOutcome::SceneRead { path, result }
        }
        FileJob::SaveScene { path, scene, view } => {
            let result = scene_file_json(&scene, &view).and_then(|json| {
                write_atomically(&path, json.as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))
            });
            FileOutcome::Written {
                path,
                kind: WrittenKind::Scene,
                result,
            }
        }
        FileJob::ExportIndicatrix { path, curves } => {
            let borrowed: Vec<(String, &TraceResult)> =
                curves.iter().map(|(name, r)| (name.clone(), r)).collect();
            let result = write_atomically(&path, indicatrix_csv(&borrowed).as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", path.display()));
            FileOutcome::Written {
                path,
                kind: WrittenKind::IndicatrixCsv,
                result,
            }
        }
        FileJob::ExportBrdf {
            path,
            result,
            phi_deg,
        } => {
            let result = brdf_csv_bytes(&result, phi_deg).and_then(|bytes| {
                write_atomically(&path, &bytes)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))
            });
            FileOutcome::Written {
                path,
                kind: WrittenKind::BrdfCsv,
                result,
            }
        }
        FileJob::ExportPlotPng {
            path,
            image,
            rect,
            pixels_per_point,
        } => {
            let result = save_plot_png(&image, rect, pixels_per_point, &path).map(|_| ());
            FileOutcome::Written {
                path,
                kind: WrittenKind::PlotPng,
                result,
            }
        }
        FileJob::ExportStudy { path, result, what } => {
            let result = study_file(&result, what).and_then(|bytes| {
                write_atomically(&path, &bytes)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))
            });
            FileOutcome::Written {
                path,
                kind: WrittenKind::Study,
                result,
            }
        }
    }
}

/// Queues jobs on the file thread; cheap to clone and `Send`, so a screenshot callback can hold one.
#[derive(Clone)]
pub struct FileJobSender {
    jobs: Sender<FileJob>,
    pending: Arc<AtomicUsize>,
}

impl FileJobSender {
    /// Queues `job`. Errors when the file thread has gone.
    pub fn submit(&self, job: FileJob) -> Result<(), String> {
        self.pending.fetch_add(1, Ordering::SeqCst);
        self.jobs.send(job).map_err(|_| {
            self.pending.fetch_sub(1, Ordering::SeqCst);
            "the file thread has stopped".to_string()
        })
    }
}

/// Handle of the file thread.
pub struct FileJobs {
    sender: FileJobSender,
    outcomes: Receiver<FileOutcome>,
}

impl FileJobs {
    /// Starts the thread; `repaint` is called after each answer.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (job_sender, job_receiver) = channel::<FileJob>();
        let (outcome_sender, outcome_receiver) = channel();
        std::thread::Builder::new()
            .name("gonio-files".into())
            .spawn(move || {
                while let Ok(job) = job_receiver.recv() {
                    if outcome_sender.send(run_file_job(job)).is_err() {
                        break;
                    }
                    repaint();
                }
            })?;
        Ok(FileJobs {
            sender: FileJobSender {
                jobs: job_sender,
                pending: Arc::new(AtomicUsize::new(0)),
            },
            outcomes: outcome_receiver,
        })
    }

    /// A sender for jobs (to move into callbacks).
    pub fn sender(&self) -> FileJobSender {
        self.sender.clone()
    }

    /// Queues `job`. Errors when the file thread has gone.
    pub fn submit(&self, job: FileJob) -> Result<(), String> {
        self.sender.submit(job)
    }

    /// Answers received so far (each one stops counting as pending once taken here, so
    /// `pending() == 0` means every answer has been handed over).
    pub fn poll(&self) -> Vec<FileOutcome> {
        let outcomes: Vec<FileOutcome> = self.outcomes.try_iter().collect();
        self.sender
            .pending
            .fetch_sub(outcomes.len(), Ordering::SeqCst);
        outcomes
    }

    /// Jobs queued whose answer has not been taken by [`FileJobs::poll`] yet.
    pub fn pending(&self) -> usize {
        self.sender.pending.load(Ordering::SeqCst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn wait_for(jobs: &FileJobs) -> Vec<FileOutcome> {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut seen = Vec::new();
        while jobs.pending() > 0 && Instant::now() < deadline {
            seen.extend(jobs.poll());
            std::thread::sleep(Duration::from_millis(2));
        }
        seen
    }

    #[test]
    fn a_saved_scene_reads_back_and_a_missing_one_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.json");
        let jobs = FileJobs::spawn(|| {}).unwrap();
        let scene = Scene {
            lamp_theta_deg: 60.0,
            ..Scene::default()
        };
        let view = ViewSettings {
            polar: true,
            ..ViewSettings::default()
        };
        jobs.submit(FileJob::SaveScene {
            path: path.clone(),
            scene: Box::new(scene.clone()),
            view: Box::new(view),
        })
        .unwrap();
        jobs.submit(FileJob::ReadScene { path: path.clone() })
            .unwrap();
        jobs.submit(FileJob::ReadScene {
            path: dir.path().join("missing.json"),
        })
        .unwrap();
        let outcomes = wait_for(&jobs);
        assert_eq!(outcomes.len(), 3);
        assert!(matches!(
            &outcomes[0],
            FileOutcome::Written {
                kind: WrittenKind::Scene,
                result: Ok(()),
                ..
            }
        ));
        match &outcomes[1] {
            FileOutcome::SceneRead {
                result: Ok(parsed), ..
            } => {
                assert_eq!(parsed.0.lamp_theta_deg, 60.0);
                assert!(parsed.1.as_ref().is_some_and(|v| v.polar));
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            &outcomes[2],
            FileOutcome::SceneRead { result: Err(_), .. }
        ));
        // Only the scene file: the temporary was renamed over it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn an_export_into_a_missing_folder_fails_with_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing/indicatrix.csv");
        let outcome = run_file_job(FileJob::ExportIndicatrix {
            path,
            curves: Vec::new(),
        });
        match outcome {
            FileOutcome::Written {
                kind: WrittenKind::IndicatrixCsv,
                result: Err(error),
                ..
            } => assert!(error.contains("indicatrix.csv"), "{error}"),
            other => panic!("{other:?}"),
        }
    }
}
