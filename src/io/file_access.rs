//! Which thread touches files.
//!
//! A desktop app must never read, write or serialise a project on the thread that draws its
//! frames: on a large site one such call freezes the window for seconds. The app marks its UI
//! thread ([`mark_ui_thread`]); every file access and project serialisation in this module's
//! crate notes itself ([`note`]), and one made on a marked thread is recorded. The app's tests
//! assert that none was ([`take_ui_thread_accesses`]). Unmarked threads (workers, the command
//! line) record nothing, and the cost is one thread-local read.

use std::cell::Cell;
use std::path::Path;
use std::sync::Mutex;

thread_local! {
    static UI_THREAD: Cell<bool> = const { Cell::new(false) };
}

static ON_UI_THREAD: Mutex<Vec<(std::thread::ThreadId, String)>> = Mutex::new(Vec::new());

/// Marks the calling thread as one that must not touch files (the app's UI thread).
pub fn mark_ui_thread() {
    UI_THREAD.with(|t| t.set(true));
}

/// Notes a file access (`what`: "read", "write", "serialise", …) of `path`.
pub fn note(what: &str, path: &Path) {
    if UI_THREAD.with(Cell::get)
        && let Ok(mut v) = ON_UI_THREAD.lock()
    {
        v.push((
            std::thread::current().id(),
            format!("{what} {}", path.display()),
        ));
    }
}

/// The accesses the calling (marked) thread made since the last call, and forgets them.
pub fn take_ui_thread_accesses() -> Vec<String> {
    let me = std::thread::current().id();
    ON_UI_THREAD
        .lock()
        .map(|mut v| {
            let (mine, others): (Vec<_>, Vec<_>) = v.drain(..).partition(|(t, _)| *t == me);
            *v = others;
            mine.into_iter().map(|(_, a)| a).collect()
        })
        .unwrap_or_default()
}

/// Reads a whole text file (noted).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    note("read", path);
    std::fs::read_to_string(path)
}
