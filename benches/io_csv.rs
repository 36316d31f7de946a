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
//! * `decimal/parse_plain_1M` — the sample reader's number parser (`io::parse_plain`) on the
//!   1 000 000 angles of a 500 000-line `aoa.csv`, each number read from where the one before
//!   ended (as the reader does), next to `decimal/baseline_fast_float2_1M`:
//!   `fast_float2::parse_partial`, which it used before, on the same numbers in the same run.

use std::hint::black_box;

use boresight::io::{parse_plain, read_aoa, read_aoa_fast_only, reference, write_site_csv};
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

/// Reads the two angles of every line of `text` (after the header) with `parse`, each number
/// starting where the one before ended, as the sample reader does: the ids are skipped to the
/// second comma, the elevation starts after the azimuth's comma, the next line after the
/// elevation's end.
fn read_angles(text: &[u8], parse: impl Fn(&[u8], usize) -> Option<(f64, usize)>) -> f64 {
    let mut i = memchr::memchr(b'\n', text).unwrap() + 1;
    let mut sum = 0.0;
    while i < text.len() {
        let first = i + memchr::memchr(b',', &text[i..]).unwrap() + 1;
        let second = first + memchr::memchr(b',', &text[first..]).unwrap() + 1;
        let (azimuth, end) = parse(text, second).unwrap();
        let (elevation, end) = parse(text, end + 1).unwrap();
        sum += azimuth + elevation;
        i = end + 1;
    }
    sum
}

fn decimal(c: &mut Criterion) {
    let project = large_site(50, 10, 1000, 3);
    let dir = tempfile::tempdir().unwrap();
    write_site_csv(&project, dir.path()).unwrap();
    let text = std::fs::read(dir.path().join("aoa.csv")).unwrap();
    let fast_float2 = |bytes: &[u8], at: usize| {
        let (v, len) = fast_float2::parse_partial::<f64, _>(&bytes[at..]).ok()?;
        Some((v, at + len))
    };
    // Both read the same numbers to the same sum.
    assert_eq!(
        read_angles(&text, parse_plain).to_bits(),
        read_angles(&text, fast_float2).to_bits()
    );
    let mut group = c.benchmark_group("decimal");
    group.sample_size(20);
    group.bench_function("parse_plain_1M", |b| {
        b.iter(|| black_box(read_angles(&text, parse_plain)))
    });
    group.bench_function("baseline_fast_float2_1M", |b| {
        b.iter(|| black_box(read_angles(&text, fast_float2)))
    });
    group.finish();
}

criterion_group!(benches, aoa_csv, decimal);
criterion_main!(benches);
