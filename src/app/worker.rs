//! The trace worker: one background thread owns every trace.
//!
//! Each change of the scene sends a [`TraceRequest`] (one job per visible surface). Submitting
//! raises the cancel flag of the request in flight, so the tracer stops at its next batch; the
//! thread then drains the channel and keeps only the newest request (bursts of slider events
//! coalesce into one trace). Progressive results stream back after each batch and the UI is asked to
//! repaint. The facet-model prediction of each job is computed here too (it integrates numerically),
//! and so is the sample of ray paths the 3D view draws.
//!
//! Ray paths asked for on their own (the 3D view's "Ray paths" switched on, or their number changed,
//! while the scene stays the same) go to a second, small thread with [`TraceWorker::submit_paths`]:
//! they neither cancel nor wait for the trace in flight, whose result stays valid.

use crate::optics::facet_indicatrix;
use crate::study::model_choice::{answer_gloss, ModelAnswer, ModelRequest};
use crate::study::StudyError;
use crate::surface::HeightMap;
use crate::trace::{
    trace_paths, trace_progressive, EdgeMode, Heightfield, RayPath, TraceConfig, TraceError,
    TraceResult,
};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// One surface to trace.
#[derive(Debug, Clone)]
pub struct TraceJob {
    pub slot: u64,
    /// The levelled map.
    pub map: Arc<HeightMap>,
    /// The heightfield the loader built, used when its edge mode is the config's.
    pub field: Option<Arc<Heightfield>>,
    pub config: TraceConfig,
    /// Total rms slope for the facet model (None: no model curve).
    pub model_slope: Option<f64>,
    /// Ray paths to sample for the 3D view (0: none).
    pub paths: usize,
    /// The model that answers for the gloss after the trace (None: the trace alone).
    pub model: Option<ModelRequest>,
}

/// Everything to trace for one state of the scene.
#[derive(Debug, Clone)]
pub struct TraceRequest {
    pub generation: u64,
    pub jobs: Vec<TraceJob>,
}

/// How soon the UI draws a partial trace result: at most about ten frames a second while tracing.
pub const PROGRESS_REPAINT: Duration = Duration::from_millis(100);

/// What the worker reports.
#[derive(Debug, Clone)]
pub enum WorkerMessage {
    /// A progress snapshot (`result.complete` on the last one).
    Progress {
        generation: u64,
        slot: u64,
        result: Box<TraceResult>,
    },
    /// The facet model I(t) at the tracer's viewing angles.
    Model {
        generation: u64,
        slot: u64,
        values: Vec<f64>,
    },
    /// The gloss from the model the scene asked for (after the trace), or why there is none.
    Answer {
        generation: u64,
        slot: u64,
        answer: Result<Box<ModelAnswer>, String>,
    },
    /// A sample of ray paths (sent before the full trace starts, or on its own).
    Paths {
        generation: u64,
        slot: u64,
        /// How many paths were asked for (fewer come back when the trace has fewer rays).
        requested: usize,
        paths: Arc<Vec<RayPath>>,
    },
    /// The ray paths could not be traced (the indicatrix is not affected).
    PathsFailed {
        generation: u64,
        slot: u64,
        requested: usize,
        error: String,
    },
    Failed {
        generation: u64,
        slot: u64,
        error: String,
    },
    /// Every job of this generation is done (or failed).
    Finished { generation: u64 },
}

impl WorkerMessage {
    pub fn generation(&self) -> u64 {
        match self {
            WorkerMessage::Progress { generation, .. }
            | WorkerMessage::Model { generation, .. }
            | WorkerMessage::Answer { generation, .. }
            | WorkerMessage::Paths { generation, .. }
            | WorkerMessage::PathsFailed { generation, .. }
            | WorkerMessage::Failed { generation, .. }
            | WorkerMessage::Finished { generation } => *generation,
        }
    }
}

/// Handle of the worker thread.
pub struct TraceWorker {
    requests: Sender<(TraceRequest, Arc<AtomicBool>)>,
    /// Ray-path-only requests, for the paths thread.
    path_requests: Sender<TraceRequest>,
    messages: Receiver<WorkerMessage>,
    current_cancel: Mutex<Arc<AtomicBool>>,
    /// Newest generation submitted and newest finished.
    submitted: AtomicU64,
    finished: Arc<AtomicU64>,
}

struct CachedField {
    slot: u64,
    map: Arc<HeightMap>,
    edges: EdgeMode,
    field: Arc<Heightfield>,
}

fn field_for(cache: &mut Vec<CachedField>, job: &TraceJob) -> Result<Arc<Heightfield>, String> {
    if let Some(field) = job.field.as_ref().filter(|f| f.edges() == job.config.edges) {
        return Ok(field.clone());
    }
    if let Some(hit) = cache.iter().find(|c| {
        c.slot == job.slot && Arc::ptr_eq(&c.map, &job.map) && c.edges == job.config.edges
    }) {
        return Ok(hit.field.clone());
    }
    let field = Arc::new(Heightfield::new(&job.map, job.config.edges).map_err(|e| e.to_string())?);
    cache.retain(|c| c.slot != job.slot || c.edges != job.config.edges);
    cache.push(CachedField {
        slot: job.slot,
        map: job.map.clone(),
        edges: job.config.edges,
        field: field.clone(),
    });
    if cache.len() > 16 {
        cache.remove(0);
    }
    Ok(field)
}

/// Samples `job.paths` ray paths of the job's trace (a few hundred rays: milliseconds).
fn paths_message(field: &Heightfield, job: &TraceJob, generation: u64) -> WorkerMessage {
    match trace_paths(field, &job.config, job.paths) {
        Ok(paths) => WorkerMessage::Paths {
            generation,
            slot: job.slot,
            requested: job.paths,
            paths: Arc::new(paths),
        },
        Err(error) => WorkerMessage::PathsFailed {
            generation,
            slot: job.slot,
            requested: job.paths,
            error: format!("ray paths: {error}"),
        },
    }
}

/// Answers a ray-path-only request: the paths of every job, no trace.
fn run_paths_request(
    request: &TraceRequest,
    cache: &mut Vec<CachedField>,
    send: &dyn Fn(WorkerMessage),
) {
    for job in request.jobs.iter().filter(|job| job.paths > 0) {
        let message = match field_for(cache, job) {
            Ok(field) => paths_message(&field, job, request.generation),
            Err(error) => WorkerMessage::PathsFailed {
                generation: request.generation,
                slot: job.slot,
                requested: job.paths,
                error: format!("ray paths: {error}"),
            },
        };
        send(message);
    }
}

fn run_request(
    request: &TraceRequest,
    cancel: &AtomicBool,
    cache: &mut Vec<CachedField>,
    send: &dyn Fn(WorkerMessage),
) {
    let generation = request.generation;
    for job in &request.jobs {
        if cancel.load(Ordering::Relaxed) {
            return;
        }
        let field = match field_for(cache, job) {
            Ok(field) => field,
            Err(error) => {
                send(WorkerMessage::Failed {
                    generation,
                    slot: job.slot,
                    error,
                });
                continue;
            }
        };
        if job.paths > 0 {
            // A few hundred rays: quick, and drawn before the full trace has finished.
            send(paths_message(&field, job, generation));
        }
        let outcome = trace_progressive(&field, &job.config, cancel, |partial| {
            send(WorkerMessage::Progress {
                generation,
                slot: job.slot,
                result: Box::new(partial.clone()),
            });
        });
        match outcome {
            Ok(result) => send(WorkerMessage::Progress {
                generation,
                slot: job.slot,
                result: Box::new(result),
            }),
            Err(TraceError::Cancelled) => return,
            Err(error) => {
                send(WorkerMessage::Failed {
                    generation,
                    slot: job.slot,
                    error: error.to_string(),
                });
                continue;
            }
        }
        if let Some(alpha) = job.model_slope {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            let angles = job.config.receptor.view_angles();
            let angles_deg: Vec<f64> = angles.iter().map(|a| a.to_degrees()).collect();
            let values = facet_indicatrix(
                job.config.lamp.theta,
                alpha,
                &job.config.material,
                job.config.receptor.aperture,
                &angles_deg,
            );
            send(WorkerMessage::Model {
                generation,
                slot: job.slot,
                values,
            });
        }
        if let Some(request) = &job.model {
            let answer = answer_gloss(
                &job.map,
                Some(&field),
                &job.config,
                request,
                cancel,
                &mut |_| {},
            );
            let answer = match answer {
                Ok(answer) => Ok(Box::new(answer)),
                Err(StudyError::Cancelled) => return,
                Err(error) => Err(error.to_string()),
            };
            send(WorkerMessage::Answer {
                generation,
                slot: job.slot,
                answer,
            });
        }
    }
    send(WorkerMessage::Finished { generation });
}

impl TraceWorker {
    /// Starts the thread; `repaint` is called after each message with how soon the UI should
    /// draw it: at once, except a partial trace result ([`PROGRESS_REPAINT`], so that a trace's
    /// batches do not each draw a frame: where the window is drawn in software, the frames would
    /// take the CPU the trace needs).
    pub fn spawn(repaint: impl Fn(Duration) + Send + Sync + 'static) -> std::io::Result<Self> {
        Self::start(repaint, None)
    }

    /// [`TraceWorker::spawn`] whose tracer thread waits until `gate` gives (or closes) before it
    /// reads its first request: the tests' hook that puts requests in its queue before it looks,
    /// so that what it coalesces does not depend on how fast the threads run.
    #[cfg(test)]
    fn spawn_gated(
        repaint: impl Fn(Duration) + Send + Sync + 'static,
        gate: Receiver<()>,
    ) -> std::io::Result<Self> {
        Self::start(repaint, Some(gate))
    }

    fn start(
        repaint: impl Fn(Duration) + Send + Sync + 'static,
        gate: Option<Receiver<()>>,
    ) -> std::io::Result<Self> {
        let (request_sender, request_receiver) = channel::<(TraceRequest, Arc<AtomicBool>)>();
        let (path_request_sender, path_request_receiver) = channel::<TraceRequest>();
        let (message_sender, message_receiver) = channel();
        let finished = Arc::new(AtomicU64::new(0));
        let finished_thread = finished.clone();
        let repaint = Arc::new(repaint);
        let paths_repaint = repaint.clone();
        let paths_sender = message_sender.clone();
        std::thread::Builder::new()
            .name("gonio-ray-paths".into())
            .spawn(move || {
                let mut cache = Vec::new();
                let send = |message: WorkerMessage| {
                    let _ = paths_sender.send(message);
                    paths_repaint(Duration::ZERO);
                };
                while let Ok(mut newest) = path_request_receiver.recv() {
                    while let Ok(newer) = path_request_receiver.try_recv() {
                        newest = newer;
                    }
                    run_paths_request(&newest, &mut cache, &send);
                }
            })?;
        std::thread::Builder::new()
            .name("gonio-tracer".into())
            .spawn(move || {
                let mut cache = Vec::new();
                let send = |message: WorkerMessage| {
                    if let WorkerMessage::Finished { generation } = &message {
                        finished_thread.fetch_max(*generation, Ordering::SeqCst);
                    }
                    let partial = matches!(
                        &message,
                        WorkerMessage::Progress { result, .. } if !result.complete
                    );
                    // The UI may have gone; the next recv ends the thread then.
                    let _ = message_sender.send(message);
                    repaint(if partial {
                        PROGRESS_REPAINT
                    } else {
                        Duration::ZERO
                    });
                };
                if let Some(gate) = gate {
                    let _ = gate.recv();
                }
                while let Ok(mut newest) = request_receiver.recv() {
                    // Coalesce a burst: keep only the newest request.
                    while let Ok(newer) = request_receiver.try_recv() {
                        newest = newer;
                    }
                    let (request, cancel) = newest;
                    if cancel.load(Ordering::Relaxed) {
                        continue;
                    }
                    run_request(&request, &cancel, &mut cache, &send);
                }
            })?;
        Ok(TraceWorker {
            requests: request_sender,
            path_requests: path_request_sender,
            messages: message_receiver,
            current_cancel: Mutex::new(Arc::new(AtomicBool::new(false))),
            submitted: AtomicU64::new(0),
            finished,
        })
    }

    /// Cancels the trace in flight and queues `request`.
    pub fn submit(&self, request: TraceRequest) {
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut current) = self.current_cancel.lock() {
            current.store(true, Ordering::SeqCst);
            *current = flag.clone();
        }
        self.submitted
            .fetch_max(request.generation, Ordering::SeqCst);
        let _ = self.requests.send((request, flag));
    }

    /// Queues a ray-path-only request (each job's `paths` paths of its config, no trace). The trace
    /// in flight goes on; a burst of path requests keeps only the newest.
    pub fn submit_paths(&self, request: TraceRequest) {
        let _ = self.path_requests.send(request);
    }

    /// Messages received so far.
    pub fn poll(&self) -> Vec<WorkerMessage> {
        self.messages.try_iter().collect()
    }

    /// Blocks for the next message up to `timeout`.
    pub fn wait(&self, timeout: Duration) -> Option<WorkerMessage> {
        self.messages.recv_timeout(timeout).ok()
    }

    /// Whether the newest submitted generation has finished.
    pub fn is_idle(&self) -> bool {
        self.finished.load(Ordering::SeqCst) >= self.submitted.load(Ordering::SeqCst)
    }
}

impl Drop for TraceWorker {
    fn drop(&mut self) {
        if let Ok(current) = self.current_cancel.lock() {
            current.store(true, Ordering::SeqCst);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::synthesis::flat;
    use std::time::{Duration, Instant};

    fn flat_job(slot: u64, rays: usize) -> TraceJob {
        let map = flat(32, 32, 1e-6).unwrap();
        TraceJob {
            slot,
            map: Arc::new(map),
            field: None,
            paths: 0,
            config: TraceConfig {
                rays,
                batch_rays: 2048,
                lamp: crate::trace::Lamp {
                    radius: 2e-6,
                    ..Default::default()
                },
                ..TraceConfig::default()
            },
            model_slope: None,
            model: None,
        }
    }

    /// Partial results ask for a frame within [`PROGRESS_REPAINT`] (coalesced by egui), the last
    /// result and the end of a request for one at once.
    #[test]
    fn partial_results_wake_the_ui_soon_and_the_last_at_once() {
        let (wakes, woken) = channel::<Duration>();
        let wakes = Mutex::new(wakes);
        let worker = TraceWorker::spawn(move |after| {
            let _ = wakes.lock().unwrap().send(after);
        })
        .unwrap();
        let mut job = flat_job(3, 4 * crate::trace::GROUP_RAYS);
        job.config.batch_seconds = 0.0; // one group of lamp rays per batch: four results
        worker.submit(TraceRequest {
            generation: 1,
            jobs: vec![job],
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut messages = Vec::new();
        while Instant::now() < deadline {
            match worker.wait(Duration::from_millis(100)) {
                Some(WorkerMessage::Finished { .. }) => {
                    messages.push(("finished", false));
                    break;
                }
                Some(WorkerMessage::Progress { result, .. }) => {
                    messages.push(("progress", result.complete))
                }
                Some(_) => messages.push(("other", false)),
                None => {}
            }
        }
        // Each wake follows its message.
        let delays: Vec<Duration> = (0..messages.len())
            .map_while(|_| woken.recv_timeout(Duration::from_secs(10)).ok())
            .collect();
        assert_eq!(delays.len(), messages.len(), "one wake per message");
        for ((kind, complete), delay) in messages.iter().zip(&delays) {
            let expected = if *kind == "progress" && !complete {
                PROGRESS_REPAINT
            } else {
                Duration::ZERO
            };
            assert_eq!(*delay, expected, "{kind} (complete: {complete})");
        }
        let partial = messages
            .iter()
            .filter(|m| **m == ("progress", false))
            .count();
        assert!(partial >= 3, "{messages:?}");
        assert!(messages.contains(&("progress", true)) && messages.contains(&("finished", false)));
    }

    /// A burst of requests queued before the tracer looks coalesces into the newest: only it
    /// is traced and finishes (the tracer is held at its gate until all five are queued, so the
    /// outcome does not depend on the threads' speed).
    #[test]
    fn bursts_coalesce_and_the_newest_generation_finishes() {
        let (open, gate) = channel();
        let worker = TraceWorker::spawn_gated(|_| {}, gate).unwrap();
        for generation in 1..=5 {
            worker.submit(TraceRequest {
                generation,
                jobs: vec![flat_job(7, 20_000)],
            });
        }
        open.send(()).unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut finished = Vec::new();
        let mut complete = Vec::new();
        let mut last_complete = None;
        while Instant::now() < deadline && !finished.contains(&5) {
            match worker.wait(Duration::from_millis(100)) {
                Some(WorkerMessage::Finished { generation }) => finished.push(generation),
                Some(WorkerMessage::Progress {
                    generation, result, ..
                }) if result.complete => {
                    complete.push(generation);
                    last_complete = Some((generation, result))
                }
                _ => {}
            }
        }
        assert_eq!(finished, [5], "only the newest request was traced");
        // (The last progress report and the result are both complete.)
        assert!(complete.iter().all(|&g| g == 5), "{complete:?}");
        let (generation, result) = last_complete.unwrap();
        assert_eq!(generation, 5);
        assert_eq!(result.rays, 20_000);
        // A flat dielectric map at 75 deg: gloss is Fresnel's R(75 deg, 1.5) (Eq. 1).
        let fresnel = crate::optics::fresnel_unpolarised(75f64.to_radians().cos(), 1.5);
        assert!(
            (result.gloss - fresnel).abs() < 1e-3,
            "{} vs {fresnel}",
            result.gloss
        );
        assert!(worker.is_idle());
    }

    #[test]
    fn ray_paths_come_with_the_trace_and_a_flat_map_reflects_each_once() {
        let worker = TraceWorker::spawn(|_| {}).unwrap();
        let mut job = flat_job(3, 4096);
        job.paths = 50;
        worker.submit(TraceRequest {
            generation: 1,
            jobs: vec![job],
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut paths = None;
        let mut finished = false;
        while Instant::now() < deadline && !finished {
            match worker.wait(Duration::from_millis(100)) {
                Some(WorkerMessage::Paths { paths: p, .. }) => paths = Some(p),
                Some(WorkerMessage::Finished { .. }) => finished = true,
                _ => {}
            }
        }
        let paths = paths.expect("the paths arrived");
        assert_eq!(paths.len(), 50);
        // A flat mirror-like map: every ray hits once and escapes along S.
        let specular = crate::trace::Lamp::default().specular();
        for path in paths.iter() {
            assert_eq!(path.bounces(), 1);
            match path.end {
                crate::trace::PathEnd::Escaped(direction) => {
                    assert!((direction - specular).length() < 1e-9)
                }
                other => panic!("{other:?}"),
            }
        }
    }

    /// Ray paths asked for on their own come while the trace is held at its gate (so they do not
    /// wait for it, whatever the threads' speed), and the trace then runs to its end (they did
    /// not cancel it).
    #[test]
    fn a_ray_path_request_neither_cancels_nor_waits_for_the_trace() {
        let (open, gate) = channel();
        let worker = TraceWorker::spawn_gated(|_| {}, gate).unwrap();
        worker.submit(TraceRequest {
            generation: 1,
            jobs: vec![flat_job(4, 400_000)],
        });
        let mut paths_job = flat_job(4, 400_000);
        paths_job.paths = 20;
        worker.submit_paths(TraceRequest {
            generation: 1,
            jobs: vec![paths_job],
        });
        match worker.wait(Duration::from_secs(30)) {
            Some(WorkerMessage::Paths {
                paths, requested, ..
            }) => assert_eq!((paths.len(), requested), (20, 20)),
            other => panic!("the paths first, while the trace waits: {other:?}"),
        }
        open.send(()).unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut order = vec!["paths"];
        while Instant::now() < deadline && !order.contains(&"finished") {
            match worker.wait(Duration::from_millis(100)) {
                Some(WorkerMessage::Progress { result, .. }) if result.complete => {
                    assert_eq!(result.rays, 400_000, "the trace ran to the end");
                    // (The last progress report and the result are both complete.)
                    if order.last() != Some(&"complete") {
                        order.push("complete");
                    }
                }
                Some(WorkerMessage::Finished { generation }) => {
                    assert_eq!(generation, 1);
                    order.push("finished");
                }
                Some(WorkerMessage::Paths { .. }) => order.push("paths again"),
                _ => {}
            }
        }
        assert_eq!(order, ["paths", "complete", "finished"]);
    }

    #[test]
    fn the_apps_trace_config_reports_a_small_first_batch_then_batches_by_time() {
        let worker = TraceWorker::spawn(|_| {}).unwrap();
        let rays = 2 * crate::trace::GROUP_RAYS + 1000;
        let mut job = flat_job(5, rays);
        let scene = crate::app::state::Scene {
            rays,
            lamp_radius_um: 2.0,
            disk_receptor: false,
            ..Default::default()
        };
        job.config = scene.trace_config().unwrap();
        worker.submit(TraceRequest {
            generation: 1,
            jobs: vec![job],
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut reports = Vec::new();
        while Instant::now() < deadline {
            match worker.wait(Duration::from_millis(100)) {
                Some(WorkerMessage::Progress { result, .. }) => reports.push(result.rays),
                Some(WorkerMessage::Finished { .. }) => break,
                _ => {}
            }
        }
        // The smallest batch that reports is one group of lamp rays (a whole lattice over the
        // lamp, so that the first plot estimates the whole spot).
        assert_eq!(
            reports.first().copied(),
            Some(crate::trace::GROUP_RAYS as u64),
            "the plot appears after the first group of rays"
        );
        assert!(reports.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(reports.last().copied(), Some(rays as u64));
    }
}
