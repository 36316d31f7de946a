//! The HTML report in a real browser: Debian's headless chromium renders the file from disk
//! (no network, a fresh profile), and its DOM holds the numbers `calibrate` prints; its
//! screenshot is a real picture (not blank); it prints to PDF. Each run is bounded in time.
//! Without chromium the test fails when `CI` is set and is skipped (saying so) otherwise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod report_html;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::TempDir;

const CHROMIUM: &str = "/usr/bin/chromium";
const LIMIT: Duration = Duration::from_secs(60);

/// Chromium's path, or `None` (skip) when it is missing and this is not CI.
fn chromium() -> Option<PathBuf> {
    let found = [CHROMIUM, "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file());
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is needed for the browser test on CI (apt-get install chromium)"
        );
        eprintln!("report_browser: chromium not found at {CHROMIUM}: skipped");
    }
    found
}

/// Runs chromium headless on `page` with `extra` arguments (its own profile in `dir`),
/// killed after [`LIMIT`]; returns its stdout.
fn run_chromium(chromium: &Path, dir: &TempDir, page: &Path, extra: &[String]) -> String {
    let profile = dir.path(&format!(
        "profile-{}",
        extra.len() + extra.iter().map(String::len).sum::<usize>()
    ));
    std::fs::create_dir_all(&profile).unwrap();
    let out_file = dir.path("chromium-stdout.txt");
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .stdout(std::fs::File::create(&out_file).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "chromium failed: {status}");
            break;
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    std::fs::read_to_string(&out_file).unwrap()
}

/// Width and height from a PNG's header. (Whether it is blank is judged from its compressed
/// size: a uniform 1200 × 2000 picture compresses to a few kilobytes.)
fn png_header(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn chromium_renders_the_report_with_the_numbers() {
    let Some(chromium) = chromium() else {
        return;
    };
    let dir = TempDir::new("report-browser");
    let site = dir.path("site.ron");
    let o = Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(["simulate", "example", "--out"])
        .arg(&site)
        .output()
        .unwrap();
    assert!(o.status.success());
    let page = dir.path("report.html");
    let o = Command::new(env!("CARGO_BIN_EXE_boresight"))
        .arg("report")
        .arg(&site)
        .arg("--out")
        .arg(&page)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cal = Command::new(env!("CARGO_BIN_EXE_boresight"))
        .arg("calibrate")
        .arg(&site)
        .output()
        .unwrap();
    let printed = String::from_utf8_lossy(&cal.stdout).into_owned();

    // The DOM as the browser built it: every pose row holds calibrate's numbers.
    let dom = run_chromium(&chromium, &dir, &page, &["--dump-dom".to_owned()]);
    assert!(
        dom.contains("<svg id=\"site-plan\""),
        "no site plan in the DOM"
    );
    let rows = report_html::cells_of_rows(&dom, "poses", "data-sensor");
    assert_eq!(rows.len(), 4, "pose rows in the rendered DOM");
    for (id, cells) in &rows {
        let line = printed
            .lines()
            .find(|l| l.split_whitespace().next() == Some(id))
            .unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        let texts: Vec<&str> = cells.iter().map(|(_, v)| v.as_str()).collect();
        assert_eq!(texts, words, "row of {id} as rendered");
    }
    assert!(report_html::element_text(&dom, "accuracy").contains("flexible"));

    // A screenshot: the size asked for, and not a blank page.
    let png = dir.path("report.png");
    run_chromium(
        &chromium,
        &dir,
        &page,
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1200,2000".to_owned(),
            "--hide-scrollbars".to_owned(),
        ],
    );
    let bytes = std::fs::read(&png).expect("a screenshot was written");
    assert_eq!(png_header(&bytes), (1200, 2000));
    assert!(
        bytes.len() > 50_000,
        "the screenshot is nearly blank ({} bytes)",
        bytes.len()
    );
    if let Ok(keep) = std::env::var("BORESIGHT_REPORT_SCREENSHOT") {
        std::fs::copy(&png, keep).unwrap();
    }

    // Printing: a PDF of several pages (one section per page).
    let pdf = dir.path("report.pdf");
    run_chromium(
        &chromium,
        &dir,
        &page,
        &[
            format!("--print-to-pdf={}", pdf.display()),
            "--no-pdf-header-footer".to_owned(),
        ],
    );
    let bytes = std::fs::read(&pdf).expect("a PDF was written");
    assert!(bytes.starts_with(b"%PDF"));
    // The page tree's `/Count N`: six sections, each on a page of its own at least.
    let text = String::from_utf8_lossy(&bytes);
    let pages = text
        .split("/Count ")
        .skip(1)
        .filter_map(|t| {
            t.split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|n| n.parse::<usize>().ok())
        })
        .max()
        .unwrap_or(0);
    assert!(
        pages >= 6,
        "{pages} pages: each section should start a page"
    );
}
