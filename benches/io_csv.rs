//! `cargo bench --bench io_csv`: reading `aoa.csv` at disk speed (issue 9).
#![allow(clippy::unwrap_used)] // a benchmark that cannot set up should stop loudly
//!
//! * `aoa_csv/stream_1M` — the streaming reader (`read_aoa`) on a 1 000 000-sample `aoa.csv`
//!   (100 sensors × 10 points × 1000 samples, written by `write_site_csv` to a temporary
//!   directory), next to `aoa_csv/baseline_reference_1M`: the reader it replaced (the whole
//!   file as characters and a `String` per field, then a table), measured in the same run as
//!   the yardstick for the ratio, and `aoa_csv/general_parser_1M`: the same fast path with
//!   its strict line parser turned off (every block through the general parser, as before
//!   the strict one was added), and `aoa_csv/strict_one_worker_1M`: the fast path with one
//!   worker (the strict parser's cost on one core).

use std::hint::black_box;

use boresight::io::{read_aoa, read_aoa_fast_only, reference, write_site_csv};
use boresight::sim::large_site;
use criterion::{Criterion, criterion_group, criterion_main};

fn aoa_csv(c: &mut Criterion) {
    let project = large_site(100, 10, 1000, 2);
    let dir = tempfile::tempdir().unwrap();
    write_site_csv(&project, dir.path()).unwrap();
    let path = dir.path().join("aoa.csv");
    let mut group = c.benchmark_group("aoa_csv");
    group.sample_size(10);
    group.bench_function("stream_1M", |b| {
        b.iter(|| {
            black_box(read_aoa(&path, &project.sensors, &project.points, None).unwrap());
        })
    });
    // The fast path without its strict line parser: every block through the general parser
    // (the reader before the strict parser was added).
    let fast_only = |workers: usize, strict: bool| {
        let read = read_aoa_fast_only(
            &path,
            &project.sensors,
            &project.points,
            None,
            8 << 20,
            workers,
            strict,
        );
        black_box(read.unwrap().unwrap());
    };
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 8));
    group.bench_function("general_parser_1M", |b| {
        b.iter(|| fast_only(workers, false))
    });
    // The strict line parser's own cost: one worker, so the time is one core's.
    group.bench_function("strict_one_worker_1M", |b| b.iter(|| fast_only(1, true)));
    group.bench_function("baseline_reference_1M", |b| {
        b.iter(|| {
            black_box(reference::read_aoa(&path, &project.sensors, &project.points, None).unwrap());
        })
    });
    group.finish();
}

criterion_group!(benches, aoa_csv);
criterion_main!(benches);
