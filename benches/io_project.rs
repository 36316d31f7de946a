//! `cargo bench --bench io_project`: reading and writing project files (issue 9).
#![allow(clippy::unwrap_used)] // a benchmark that cannot set up should stop loudly
//!
//! The site is `boresight simulate site` (200 sensors × 30 points × 100 samples = 600 000
//! samples). Format 2 (samples as packed f64 base64 columns) is measured next to format 1
//! (samples as decimal-degree tuples, the format before issue 9), written here with Rust's
//! shortest round-trip degrees (as long as or longer than version 1's) and read by today's
//! reader, and next to the floor: copying the format-2 text once
//! (what any reader of that many bytes costs).

use std::fmt::Write;
use std::hint::black_box;
use std::path::Path;

use boresight::io::{parse_project, project_to_string};
use boresight::model::Project;
use boresight::sim::large_site;
use criterion::{Criterion, criterion_group, criterion_main};

/// The project in format 1: the current text with the sample block rewritten as v1 tuples.
fn version_1_text(project: &Project) -> String {
    let text = project_to_string(project).unwrap();
    let head_end = text.find("    samples: [").unwrap();
    let mut out = text[..head_end].replacen("format_version: 2,", "format_version: 1,", 1);
    out.push_str("    samples: [\n");
    for s in &project.samples {
        write!(
            out,
            "        (sensor: \"{}\", point: \"{}\", aoa_deg: [",
            s.sensor, s.point
        )
        .unwrap();
        for (a, e) in s.azimuth_rad().iter().zip(s.elevation_rad()) {
            write!(out, "({:?}, {:?}), ", a.to_degrees(), e.to_degrees()).unwrap();
        }
        out.push_str("]),\n");
    }
    out.push_str("    ],\n)\n");
    out
}

fn project_files(c: &mut Criterion) {
    let project = large_site(200, 30, 100, 2);
    let v2 = project_to_string(&project).unwrap();
    let v1 = version_1_text(&project);
    // Both texts hold the same project.
    let from_v1 = parse_project(Path::new("v1.ron"), &v1).unwrap();
    assert_eq!(from_v1.sample_count(), project.sample_count());
    eprintln!(
        "600 000 samples: format 2 is {:.1} MB, format 1 is {:.1} MB",
        v2.len() as f64 / 1e6,
        v1.len() as f64 / 1e6
    );

    let mut g = c.benchmark_group("project_600k");
    g.sample_size(10);
    g.bench_function("baseline_copy_text", |b| b.iter(|| black_box(v2.clone())));
    g.bench_function("write_v2", |b| {
        b.iter(|| black_box(project_to_string(&project).unwrap()))
    });
    g.bench_function("read_v2", |b| {
        b.iter(|| black_box(parse_project(Path::new("v2.ron"), &v2).unwrap()))
    });
    g.bench_function("read_v1", |b| {
        b.iter(|| black_box(parse_project(Path::new("v1.ron"), &v1).unwrap()))
    });
    g.bench_function("clone_project", |b| b.iter(|| black_box(project.clone())));
    g.finish();
}

criterion_group!(benches, project_files);
criterion_main!(benches);
