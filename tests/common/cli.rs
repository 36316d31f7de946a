//! Running the `boresight` binary from a test: its output, exit code and streams as text.

use std::process::{Command, Output};

/// `boresight ARGS…`, run to the end.
pub fn boresight(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(args)
        .output()
        .unwrap()
}

/// The exit code (a test fails if the process was killed by a signal).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    text(&o.stdout)
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// Bytes as text (invalid UTF-8 replaced).
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
