//! The parallel fast path of `aoa.csv` against the reference reader: on clean files spanning
//! many blocks (small blocks, 1–3 workers) it is taken and gives the reference's series and
//! warnings; with an anomaly far into the file it gives up and the exact reader gives the
//! reference's error text.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::fmt::Debug;
use std::path::{Path, PathBuf};

use boresight::io::{
    IoError, Progress, Visit, read_aoa_fast_only, read_aoa_with_block_size, read_points,
    read_sensors, read_visits, reference,
};
use boresight::model::{Sensor, SurveyPoint};
use common::TempDir;

fn show<T: Debug>(r: Result<T, IoError>) -> String {
    match r {
        Ok(v) => format!("{v:?}"),
        Err(e) => format!("error: {e}"),
    }
}

struct Site {
    dir: TempDir,
    sensors: Vec<Sensor>,
    points: Vec<SurveyPoint>,
    visits: Vec<Visit>,
}

fn site(name: &str) -> Site {
    let dir = TempDir::new(name);
    let s = dir.file(
        "sensors.csv",
        "sensor,x,y,z,yaw,pitch,roll\nS1,0,0,2,0,0,0\nS2,1,0,2,0,0,0\nA1,0,1,2,0,0,0\n",
    );
    let p = dir.file(
        "points.csv",
        "point,x,y,z\nP1,1,1,0\nP01,2,1,0\nP02,1,2,0\nA,1,1,1\nB,2,2,1\n",
    );
    let points = read_points(&p).unwrap().0;
    let v = dir.file("visits.csv", "point,start,end\nP1,0,10\nP01,5,20\n");
    let visits = read_visits(&v, &points).unwrap().0;
    Site {
        sensors: read_sensors(&s).unwrap().0,
        points,
        visits,
        dir,
    }
}

/// A small deterministic generator.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: u64) -> usize {
        (self.next() % n) as usize
    }
    fn unit(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 31) as f64
    }
}

#[derive(Clone, Copy, Default)]
struct Shape {
    crlf: bool,
    spaces: bool,
    time: bool,
    /// Some times empty (in some series only).
    gaps: bool,
    radians: bool,
    /// Series interleave (A, B, A) rather than coming one after the other.
    interleave: bool,
    /// A BOM, a comment and a blank line before the header, an unknown column, blank and
    /// whitespace-only lines among the rows, no line break at the end.
    extras: bool,
}

const SENSORS: [&str; 3] = ["S1", "S2", "A1"];
const POINTS: [&str; 5] = ["P1", "P01", "P02", "A", "B"];

/// A clean `aoa.csv` of `rows` rows.
fn clean(shape: Shape, rows: usize, seed: u64) -> Vec<String> {
    let mut rng = Lcg(seed);
    let (az, el) = if shape.radians {
        ("azimuth_rad", "elevation_rad")
    } else {
        ("azimuth", "elevation")
    };
    let mut header = format!("sensor,point,{az},{el}");
    if shape.time {
        header.push_str(",time");
    }
    if shape.extras {
        header.push_str(",rssi");
    }
    let mut lines = Vec::new();
    if shape.extras {
        lines.push("\u{feff}# made for a test".to_string());
        lines.push("   ".to_string());
    }
    lines.push(header);
    let (mut s, mut p) = (0, 0);
    let mut t = 0.0;
    for k in 0..rows {
        if shape.interleave {
            (s, p) = (rng.below(3), rng.below(5));
        } else if rng.below(40) == 0 {
            (s, p) = ((s + 1) % 3, (p + 2) % 5);
        }
        let (a, e) = if shape.radians {
            ((rng.unit() - 0.5) * 6.0, (rng.unit() - 0.5) * 3.0)
        } else {
            ((rng.unit() - 0.5) * 359.0, (rng.unit() - 0.5) * 179.0)
        };
        let sep = if shape.spaces && k % 3 == 0 {
            ", "
        } else if shape.spaces && k % 5 == 0 {
            " ,\t"
        } else {
            ","
        };
        // Numbers in the forms a file may hold besides the shortest one (the fast path reads
        // them straight from the bytes).
        let a = match k % 13 {
            3 => format!("{a:e}"),
            5 if a >= 0.0 => format!("+{a}"),
            7 => format!("{a:.0}."),
            9 => format!("{a:.2}"),
            _ => format!("{a}"),
        };
        let e = match k % 11 {
            4 => format!("{e:E}"),
            6 if e.abs() < 1.0 => format!("{e:.3}").replacen("0.", ".", 1),
            _ => format!("{e}"),
        };
        let mut line = format!("{}{sep}{}{sep}{a}{sep}{e}", SENSORS[s], POINTS[p]);
        if shape.time {
            t += 0.01;
            if shape.gaps && s == 1 && rng.below(50) == 0 {
                line.push(',');
            } else {
                line.push_str(&format!("{sep}{t}"));
            }
        }
        if shape.extras {
            line.push_str(",-60");
            if k % 97 == 0 {
                lines.push(String::new());
            }
            if k % 89 == 0 {
                lines.push(" \t ".to_string());
            }
        }
        lines.push(line);
    }
    lines
}

fn join(lines: &[String], shape: Shape) -> Vec<u8> {
    let eol = if shape.crlf { "\r\n" } else { "\n" };
    let mut text = lines.join(eol);
    if !shape.extras {
        text.push_str(eol);
    }
    text.into_bytes()
}

fn write(site: &Site, name: &str, bytes: &[u8]) -> PathBuf {
    let path = site.dir.path(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

const BLOCKS: [usize; 3] = [64, 300, 4096];

/// The fast path is taken and agrees with the reference, with and without visits.
fn assert_fast_and_same(site: &Site, path: &Path) {
    for visits in [None, Some(site.visits.as_slice())] {
        let expected = show(reference::read_aoa(
            path,
            &site.sensors,
            &site.points,
            visits,
        ));
        assert!(!expected.starts_with("error"), "{expected}");
        for block in BLOCKS {
            for workers in 1..=3 {
                // With its strict line parser, and with the general parser alone.
                for strict in [true, false] {
                    let fast = read_aoa_fast_only(
                        path,
                        &site.sensors,
                        &site.points,
                        visits,
                        block,
                        workers,
                        strict,
                    )
                    .unwrap();
                    assert!(fast.is_some(), "the fast path gave up (block {block})");
                    assert_eq!(
                        format!("{:?}", fast.unwrap()),
                        expected,
                        "block {block}, {workers} workers, strict {strict}"
                    );
                }
                let full = read_aoa_with_block_size(
                    path,
                    &site.sensors,
                    &site.points,
                    visits,
                    &Progress::new(),
                    block,
                    workers,
                );
                assert_eq!(show(full), expected);
            }
        }
    }
}

/// The fast path gives up and the whole reader gives the reference's answer.
fn assert_fallback_and_same(site: &Site, path: &Path) -> String {
    let expected = show(reference::read_aoa(path, &site.sensors, &site.points, None));
    for block in BLOCKS {
        for workers in 1..=3 {
            for strict in [true, false] {
                let fast = read_aoa_fast_only(
                    path,
                    &site.sensors,
                    &site.points,
                    None,
                    block,
                    workers,
                    strict,
                )
                .unwrap();
                assert!(fast.is_none(), "the fast path did not give up");
            }
            let full = read_aoa_with_block_size(
                path,
                &site.sensors,
                &site.points,
                None,
                &Progress::new(),
                block,
                workers,
            );
            assert_eq!(show(full), expected, "block {block}, {workers} workers");
        }
    }
    expected
}

#[test]
fn clean_files_take_the_fast_path_and_read_the_same() {
    let site = site("aoa-fast-clean");
    let shapes = [
        Shape::default(),
        Shape {
            crlf: true,
            spaces: true,
            ..Shape::default()
        },
        Shape {
            time: true,
            ..Shape::default()
        },
        Shape {
            time: true,
            gaps: true,
            interleave: true,
            ..Shape::default()
        },
        Shape {
            radians: true,
            time: true,
            gaps: true,
            crlf: true,
            ..Shape::default()
        },
        Shape {
            interleave: true,
            spaces: true,
            ..Shape::default()
        },
        Shape {
            extras: true,
            time: true,
            crlf: true,
            spaces: true,
            ..Shape::default()
        },
        Shape {
            extras: true,
            radians: true,
            interleave: true,
            ..Shape::default()
        },
    ];
    for (k, shape) in shapes.into_iter().enumerate() {
        let bytes = join(&clean(shape, 1500, k as u64 + 1), shape);
        let path = write(&site, &format!("clean{k}.csv"), &bytes);
        assert_fast_and_same(&site, &path);
    }
}

#[test]
fn an_anomaly_far_into_the_file_gives_the_reference_error() {
    let site = site("aoa-fast-anomaly");
    let shape = Shape {
        time: true,
        ..Shape::default()
    };
    let lines = clean(shape, 1500, 7);
    let at = 1300;
    let row: Vec<String> = lines[at].split(',').map(str::to_owned).collect();
    let with = |f: &dyn Fn(&mut Vec<String>)| {
        let mut r = row.clone();
        f(&mut r);
        r.join(",")
    };
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("unknown sensor", with(&|r| r[0] = "S9".into()).into_bytes()),
        ("unknown point", with(&|r| r[1] = "P9".into()).into_bytes()),
        ("bad number", with(&|r| r[2] = "1.2.3".into()).into_bytes()),
        ("empty number", with(&|r| r[3] = " ".into()).into_bytes()),
        ("not finite", with(&|r| r[2] = "inf".into()).into_bytes()),
        ("bad time", with(&|r| r[4] = "x".into()).into_bytes()),
        ("out of range", with(&|r| r[3] = "90.5".into()).into_bytes()),
        ("a quote", with(&|r| r[0] = "\"S1\"".into()).into_bytes()),
        (
            "an open quote",
            with(&|r| r[0] = "\"S1".into()).into_bytes(),
        ),
        ("a comment", b"  # a comment".to_vec()),
        (
            "too many fields",
            with(&|r| r.push("1".into())).into_bytes(),
        ),
        ("too few fields", with(&|r| r.truncate(3)).into_bytes()),
        ("a lone CR", with(&|r| r[2].push('\r')).into_bytes()),
        ("invalid UTF-8", {
            let mut b = with(&|r| r[1] = "P1".into()).into_bytes();
            b.insert(1, 0xff);
            b
        }),
    ];
    let mut errors = 0;
    for (name, bad) in cases {
        let mut bytes = join(&lines[..at], shape);
        bytes.extend_from_slice(&bad);
        bytes.push(b'\n');
        bytes.extend_from_slice(&join(&lines[at + 1..], shape));
        let path = write(&site, "bad.csv", &bytes);
        let answer = assert_fallback_and_same(&site, &path);
        println!("{name}: {answer}");
        errors += usize::from(answer.starts_with("error"));
    }
    // The comment and the quoted id are no errors.
    assert_eq!(errors, 12);
}

#[test]
fn files_the_fast_path_leaves_to_the_reader_read_the_same() {
    let site = site("aoa-fast-other");
    for text in [
        "sensor,point,azimuth,elevation\n",
        "sensor,point,azimuth,elevation\n\n  \n",
        "",
        "sensor,azimuth,elevation\nS1,1,2\n",
        "sensor,point,azimuth\nS1,P1,1\n",
        "\"sensor\",point,azimuth,elevation\nS1,P1,1,2\n",
        "sensor,point,azimuth,elevation\rS1,P1,1,2\n",
    ] {
        let path = write(&site, "other.csv", text.as_bytes());
        assert_fallback_and_same(&site, &path);
    }
    // Without a point column the samples go to visits by time: the exact reader's job.
    let path = write(
        &site,
        "visits.csv",
        b"sensor,azimuth,elevation,time\nS1,1,2,3\nS1,1,2,50\n",
    );
    let fast = read_aoa_fast_only(
        &path,
        &site.sensors,
        &site.points,
        Some(&site.visits),
        64,
        2,
        true,
    );
    assert!(fast.unwrap().is_none());
}

#[test]
fn a_cancelled_read_stops() {
    let site = site("aoa-fast-cancel");
    let shape = Shape::default();
    let path = write(&site, "c.csv", &join(&clean(shape, 500, 3), shape));
    let p = Progress::new();
    p.cancel();
    let r = read_aoa_with_block_size(&path, &site.sensors, &site.points, None, &p, 64, 2);
    assert!(matches!(r, Err(IoError::Cancelled { .. })));
}
