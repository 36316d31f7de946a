//! "Initialise automatically": a sensor's pose found from its measurements alone (P3P and
//! RANSAC, then the flexible solve: [`crate::solve::solve_sensor_automatic_data`]) becomes its
//! rough pose, so the next solve starts from it.
//!
//! The report the live solve already has is used when it carries the automatic result (the
//! solve initialised automatically because the rough pose was missing, failed or suspect);
//! otherwise the initialisation runs for that sensor (~20 µs – 2 ms: on the UI thread for one
//! sensor, on a worker for all of them, [`Job`]). Nothing here touches the document:
//! [`automatic_start`] computes, [`with_automatic_rough`] builds the sensor the app's one
//! undoable edit sets.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};

use crate::geometry::{Pose, PoseParam};
use crate::model::{RoughKnown, Sensor};
use crate::solve::{
    Degeneracy, InitReport, RefinedStart, SensorData, SolveReport, SolverSettings, Status,
    Termination, solve_sensor_automatic_data,
};

/// Where the automatic initialisation led for one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoStart {
    /// The refined automatic pose.
    pub pose: Pose,
    /// Its status after refinement.
    pub status: Status,
    /// Other poses that explain the points about as well (ambiguity).
    pub rivals: usize,
}

/// Relative cost decrease that makes one refined start better than another (as the solve's
/// own choice, `solve::auto`).
const BETTER_COST_RATIO: f64 = 0.99;

/// True if refined start `a` ranks above `b`: status ok first, then more points used, then a
/// cost at least 1 % lower.
pub fn ranks_above(a: &RefinedStart, b: &RefinedStart) -> bool {
    let rank = |r: &RefinedStart| (r.status == Status::Ok, r.used_points);
    if rank(a) != rank(b) {
        return rank(a) > rank(b);
    }
    a.cost < BETTER_COST_RATIO * b.cost
}

/// The automatic result of an initialisation report, or why there is none.
fn start_of(init: &InitReport, report: &SolveReport) -> Result<AutoStart, String> {
    match &init.automatic {
        Some(a) if a.pose.is_finite() => Ok(AutoStart {
            pose: a.pose,
            status: a.status,
            rivals: init.rivals.len(),
        }),
        _ => Err(init
            .failure
            .clone()
            .unwrap_or_else(|| report.termination.explain())),
    }
}

/// The automatic initialisation of `sensor`: from `report` when it carries one, else computed
/// from `data` (`None` while the sensor's samples are still being aggregated).
pub fn automatic_start(
    sensor: &Sensor,
    report: Option<&SolveReport>,
    data: Option<&SensorData>,
    settings: &SolverSettings,
) -> Result<AutoStart, String> {
    if let Some(r) = report
        && let Some(init) = &r.initialisation
        && init.automatic.is_some()
    {
        return start_of(init, r);
    }
    let Some(data) = data else {
        return Err("its samples are still being read: try again in a moment".into());
    };
    let report = solve_sensor_automatic_data(sensor, data, settings);
    match &report.initialisation {
        Some(init) => start_of(init, &report),
        None => Err(report.termination.explain()),
    }
}

/// `sensor` with `pose` as its whole, known rough pose; fixed parameters keep their given
/// values (angles wrapped as the table shows them).
pub fn with_automatic_rough(sensor: &Sensor, pose: &Pose) -> Sensor {
    let mut a = pose.wrapped().to_array();
    let given = sensor.rough_pose.to_array();
    let known = sensor.rough_known;
    for p in PoseParam::ALL {
        let part_known = if p.is_angle() {
            known.orientation
        } else {
            known.position
        };
        if sensor.fixed.contains(p) && part_known {
            a[p.index()] = given[p.index()];
        }
    }
    let mut s = sensor.clone();
    s.rough_pose = Pose::from_array(a);
    s.rough_known = RoughKnown::ALL;
    s
}

/// The candidate poses of an ambiguous solve, with their costs (best first).
pub fn ambiguous_poses(report: &SolveReport) -> Option<(&[[f64; 6]], &[f64])> {
    match &report.termination {
        Termination::DegenerateGeometry(Degeneracy::AmbiguousPose { poses, costs }) => {
            Some((poses.as_slice(), costs.as_slice()))
        }
        _ => None,
    }
}

/// A pose as one line: `x, y, z m; yaw, pitch, roll °`.
pub fn pose_text(pose: &Pose) -> String {
    let p = pose.wrapped();
    format!(
        "{:.2}, {:.2}, {:.2} m; {:.1}, {:.1}, {:.1}°",
        p.position_m.x,
        p.position_m.y,
        p.position_m.z,
        p.yaw_rad.to_degrees(),
        p.pitch_rad.to_degrees(),
        p.roll_rad.to_degrees()
    )
}

/// The result for each sensor (project index), in the order asked.
pub type Results = Vec<(usize, Result<AutoStart, String>)>;

/// "Initialise all automatically" on a worker thread: the initialisation of a sensor takes up
/// to ~2 ms (measured: 200 sensors of 12 points, 0.34 s), too long for one frame on a large
/// site. The worker gets owned copies (the sensors, their aggregated data, the settings); the
/// UI thread takes the results at the start of a frame and applies them only if the project
/// is still the one they were computed for ([`Job::against`]). Dropping the job (another
/// project, another request) stops the worker after the sensor it is on.
#[derive(Debug)]
pub struct Job {
    /// (document generation, history state) the results are for.
    pub against: (u64, u64),
    /// The sensors asked for, in order.
    pub indices: Vec<usize>,
    /// Results known before the worker started (from the reports, or failures).
    ready: Results,
    total: usize,
    done: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    rx: Receiver<Results>,
}

impl Drop for Job {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// What a sensor needs computed on the worker: (index, sensor, its aggregated data).
pub type Work = Vec<(usize, Sensor, SensorData)>;

impl Job {
    /// Starts the worker on `work`; `ready` are the results already known; `notify` is
    /// called when the results are ready (a repaint).
    pub fn start(
        against: (u64, u64),
        indices: Vec<usize>,
        ready: Results,
        work: Work,
        settings: SolverSettings,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        let (tx, rx) = channel();
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let total = work.len();
        let (d, c) = (Arc::clone(&done), Arc::clone(&cancel));
        std::thread::spawn(move || {
            let mut out = Vec::with_capacity(work.len());
            for (i, sensor, data) in work {
                if c.load(Ordering::Relaxed) {
                    return;
                }
                out.push((i, automatic_start(&sensor, None, Some(&data), &settings)));
                d.fetch_add(1, Ordering::Relaxed);
            }
            // Nobody listens if the job was dropped meanwhile.
            let _ = tx.send(out);
            notify();
        });
        Self {
            against,
            indices,
            ready,
            total,
            done,
            cancel,
            rx,
        }
    }

    /// (sensors computed, sensors to compute).
    pub fn progress(&self) -> (usize, usize) {
        (self.done.load(Ordering::Relaxed), self.total)
    }

    fn merged(&mut self, computed: Results) -> Results {
        let mut all = std::mem::take(&mut self.ready);
        all.extend(computed);
        // A worker that died (a bug) leaves sensors without a result: say so, never skip them.
        for &i in &self.indices {
            if !all.iter().any(|(k, _)| *k == i) {
                all.push((i, Err("the initialisation stopped unexpectedly".into())));
            }
        }
        let order = |i: &usize| self.indices.iter().position(|k| k == i);
        all.sort_by_key(|(i, _)| order(i));
        all
    }

    /// The results, once the worker is done (`None` while it works).
    pub fn try_take(&mut self) -> Option<Results> {
        match self.rx.try_recv() {
            Ok(r) => Some(self.merged(r)),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(self.merged(Vec::new())),
        }
    }

    /// Waits for the results (tests; frames never wait).
    pub fn wait(&mut self) -> Results {
        let computed = self.rx.recv().unwrap_or_default();
        self.merged(computed)
    }
}
