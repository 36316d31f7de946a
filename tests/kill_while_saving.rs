//! Saving survives `kill -9`: a child process saving a project (`boresight calibrate site.ron
//! --save`) is killed at a random moment; afterwards the file is always either the old project
//! or the new one (with the solution stored), and it loads.
//!
//! A few trials run by default; the full run of 200 trials is ignored by default:
//! `cargo test --release --test kill_while_saving -- --ignored`.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use boresight::io::{load_project, save_project};
use boresight::sim::{Rng, large_site};
use common::TempDir;

/// How long one save takes here (for spreading the kill moments over it).
fn time_one_save(dir: &TempDir, old: &std::path::Path) -> Duration {
    let path = dir.path("timing.ron");
    std::fs::copy(old, &path).unwrap();
    let t = Instant::now();
    let status = Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(["calibrate", &path.display().to_string(), "--save"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.code().is_some_and(|c| c <= 1), "{status:?}");
    t.elapsed()
}

fn trials(n: usize, seed: u64) {
    let dir = TempDir::new(&format!("kill-save-{n}"));
    let project = large_site(40, 15, 60, 5);
    let old_path = dir.path("old.ron");
    save_project(&old_path, &project).unwrap();
    let old = load_project(&old_path).unwrap();
    let full = time_one_save(&dir, &old_path);
    let mut rng = Rng::new(seed);
    let (mut old_seen, mut new_seen) = (0, 0);
    for k in 0..n {
        let path = dir.path("site.ron");
        std::fs::copy(&old_path, &path).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_boresight"))
            .args(["calibrate", &path.display().to_string(), "--save"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Anywhere from the start to a little past the end of a save.
        let wait = full.mul_f64(rng.range(0.0, 1.2));
        std::thread::sleep(wait);
        let _ = child.kill(); // SIGKILL on Unix
        let _ = child.wait();
        let now = load_project(&path)
            .unwrap_or_else(|e| panic!("trial {k} (killed after {wait:?}): unreadable: {e}"));
        if now == old {
            old_seen += 1;
        } else {
            // The new project: the same sites with the solution stored.
            assert_eq!(now.sensors.len(), old.sensors.len(), "trial {k}");
            assert_eq!(now.samples, old.samples, "trial {k}");
            assert!(
                now.sensors.iter().all(|s| s.solved.is_some()),
                "trial {k}: neither the old nor the new project"
            );
            new_seen += 1;
        }
        // A kill can leave a temporary behind (nothing runs after SIGKILL), but only under a
        // hidden name of its own, never as a project file.
        for e in std::fs::read_dir(&dir.0).unwrap().filter_map(Result::ok) {
            let name = e.file_name().to_string_lossy().into_owned();
            let expected = ["old.ron", "site.ron", "timing.ron"].contains(&name.as_str())
                || (name.starts_with(".site.ron.")
                    && (name.ends_with(".tmp") || name.ends_with(".old")));
            assert!(expected, "trial {k}: unexpected file {name}");
        }
    }
    eprintln!("{n} trials: old {old_seen}, new {new_seen} (one save ≈ {full:?})");
}

#[test]
fn a_killed_save_leaves_the_old_or_the_new_project() {
    trials(6, 11);
}

#[test]
#[ignore = "200 trials: cargo test --release --test kill_while_saving -- --ignored"]
fn two_hundred_killed_saves() {
    trials(200, 12);
}
