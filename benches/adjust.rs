//! `cargo bench --bench adjust`: one joint (TDOA + AOA) site adjustment from a rough start,
//! Schur complement vs dense normal equations.
#![allow(clippy::unwrap_used)] // a benchmark that cannot set up should stop loudly
//!
//! * `adjust/6x40/{schur,dense}` — the six-sensor hall, 40 unknown tag positions and 4
//!   surveyed points, every sensor seeing every point (7 · 6 − 1 + 3 · 40 = 161 parameters).
//! * `adjust/200x2000/schur` — 200 sensors on a 10 m grid, 2000 unknown tag positions and 40
//!   surveyed points, each seen by the sensors within 15 m (≈ 7 on average): 1399 reduced
//!   parameters, 7399 in all. The dense solver on it is timed once after the benchmarks
//!   (given up after 120 s: it factors a 7399² matrix every iteration).

use std::hint::black_box;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use boresight::adjust::{SiteInput, adjust};
use boresight::lsq::LinearSolver;
use boresight::sim::{AdjustSiteConfig, Rng, adjust_input, perturbed};
use criterion::Criterion;

fn site(sensors: usize, tags: usize, surveyed: usize, radius: Option<f64>) -> SiteInput {
    let mut rng = Rng::new(77);
    let truth = adjust_input(
        &AdjustSiteConfig {
            sensors,
            tags,
            surveyed,
            tdoa_sigma_m: Some(0.05),
            aoa_sigma_rad: Some(0.01),
            visible_radius_m: radius,
            ..AdjustSiteConfig::default()
        },
        &mut rng,
    );
    let mut input = perturbed(&truth, 0.1, 0.01, &mut rng);
    input.options.max_iterations = 100;
    input
}

fn with(input: &SiteInput, linear: LinearSolver) -> SiteInput {
    let mut i = input.clone();
    i.options.linear = linear;
    i
}

fn benches(c: &mut Criterion) {
    let small = site(6, 40, 4, None);
    let mut g = c.benchmark_group("adjust");
    g.sample_size(20);
    for (name, linear) in [
        ("schur", LinearSolver::Schur),
        ("dense", LinearSolver::Dense),
    ] {
        let input = with(&small, linear);
        let r = adjust(&input).unwrap();
        eprintln!(
            "6x40 {name}: {:?} after {} iterations, {} parameters",
            r.lsq.termination, r.lsq.iterations, r.lsq.analysis.parameter_count
        );
        g.bench_function(format!("6x40/{name}"), |b| {
            b.iter(|| adjust(black_box(&input)).unwrap())
        });
    }
    let big = with(&site(200, 2000, 40, Some(15.0)), LinearSolver::Schur);
    let seen = big.aoa.len() as f64 / big.points.len() as f64;
    let r = adjust(&big).unwrap();
    eprintln!(
        "200x2000 schur: {:?} after {} iterations, {} parameters, {seen:.1} sensors per point",
        r.lsq.termination, r.lsq.iterations, r.lsq.analysis.parameter_count
    );
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("200x2000/schur", |b| {
        b.iter(|| adjust(black_box(&big)).unwrap())
    });
    g.finish();
}

/// The dense solver on the big site once, given up after `limit`.
fn dense_once(limit: Duration) {
    let input = with(&site(200, 2000, 40, Some(15.0)), LinearSolver::Dense);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let t = Instant::now();
        let r = adjust(&input).unwrap();
        let _ = tx.send((t.elapsed(), r.lsq.iterations));
    });
    match rx.recv_timeout(limit) {
        Ok((t, it)) => eprintln!("200x2000 dense: {:.1} s ({it} iterations)", t.as_secs_f64()),
        Err(_) => eprintln!("200x2000 dense: not finished after {} s", limit.as_secs()),
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
    if std::env::args().any(|a| a == "--bench") {
        dense_once(Duration::from_secs(120));
    }
    // The dense thread may still run: stop here.
    std::process::exit(0);
}
