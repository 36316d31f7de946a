//! # Boresight
//!
//! Calibrates the poses (x, y, z, yaw, pitch, roll) of angle-of-arrival sensors of an indoor
//! real-time location system from the angles they measure of a tag placed at surveyed points,
//! after T. Koskinen, *UWB in 3D indoor positioning and base station calibration* (MSc thesis,
//! University of Vaasa, 2010), ch. 5.2.
//!
//! This crate is the UI-free core; the desktop app (feature `gui`) is a thin layer over it.
//!
//! * [`geometry`] — frames, poses, AOA ↔ bearing ↔ image plane (CONVENTIONS.md);
//! * [`model`] — the project: sensors, points, samples, settings;
//! * [`correction`] — angle-correction maps applied to raw samples (thesis 5.2.4);
//! * [`aggregate`] — robust per-(sensor, point) aggregation of raw samples;
//! * [`lsq`] — the one least-squares core (Gauss-Newton/LM, robust weights, dense or Schur
//!   solves, covariance blocks, named null directions);
//! * [`adjust`] — the site adjustment: poses, cable offsets and tag positions from AOA/TDOA;
//! * [`solve`] — the flexible calibration (Gauss-Newton), the Ubisense baselines, reports;
//! * [`io`] — CSV interchange files, the RON project file, solved-pose outputs;
//! * [`locate`] — tag positions from the AOA (and TDOA) of calibrated sensors (triangulation, robust GN, covariance);
//! * [`calibrate`] — a project's calibration: per sensor, or a configuration of the site
//!   adjustment (TDOA self-calibration, cable offsets, the hybrid, a joint adjustment);
//! * [`capture`] — live angle samples: an MQTT broker (Silicon Labs), a serial port (u-blox),
//!   a replayed vendor log; UI-free workers and a channel of events;
//! * [`sim`] — seeded simulation: the example project, Monte Carlo and the Cramér-Rao bound;
//! * [`session`] — editing live: edits with inverses, undo/redo, re-solving what changed;
//! * `app` (feature `gui`) — the desktop app (egui), a thin layer over [`session`];
//! * [`report`] — the calibration report: one self-contained HTML file to hand over;
//! * [`cli`] — the `boresight` command line.

pub mod adjust;
pub mod aggregate;
#[cfg(feature = "gui")]
pub mod app;
pub mod calibrate;
pub mod capture;
pub mod cli;
pub mod correction;
pub mod geometry;
pub mod io;
mod linalg;
pub mod locate;
pub mod lsq;
pub mod model;
pub mod report;
pub mod session;
pub mod sim;
pub mod solve;
pub mod stats;
pub mod text;
