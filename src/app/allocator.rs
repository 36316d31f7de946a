//! Tuning of glibc's allocator for the app's frames.
//!
//! Every frame egui builds its shapes and meshes in fresh buffers of up to a few megabytes and
//! frees them again. glibc's `malloc` serves an allocation above its *mmap threshold* with a
//! fresh `mmap` (whose pages fault in, zeroed, on first touch) and returns it on free; the
//! threshold moves with what the program freed before, so the same frame can cost 60 % more
//! depending on the allocation history. Measured with `cargo bench --bench ui` on the
//! 200-sensor site: 6.3 ms a frame with the dynamic threshold (8.8 % of the profile in page
//! faults), 3.9 ms with it fixed at 4 MiB and the heap trimmed only above 64 MiB. Fixing it
//! (`M_MMAP_THRESHOLD`, which also stops it moving) keeps buffers under 4 MiB on the heap, and
//! `M_TRIM_THRESHOLD` keeps the heap from shrinking and growing again every frame; larger
//! allocations (sample columns of big sites) are still mapped and given back when freed. Elsewhere (other C libraries, other systems)
//! this does nothing.

use std::sync::Once;

/// Allocations of this size and above are mapped (and unmapped when freed).
const MMAP_THRESHOLD_BYTES: i32 = 4 << 20;

/// Free memory at the top of the heap is given back to the system only above this much (the
/// default, 128 KiB or twice a moved mmap threshold, gave back and faulted in again the
/// frame's buffers every frame).
const TRIM_THRESHOLD_BYTES: i32 = 64 << 20;

/// Sets glibc's mmap threshold once per process (see the module docs).
pub(crate) fn tune_for_frames() {
    static ONCE: Once = Once::new();
    ONCE.call_once(set_threshold);
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_threshold() {
    // glibc's `mallopt(3)`: `M_MMAP_THRESHOLD` is -3.
    unsafe extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    // SAFETY: `mallopt` only changes allocator parameters; any value is accepted or refused
    // (return 0), and glibc serialises it with allocations.
    unsafe {
        let _ = mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES);
        let _ = mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn set_threshold() {
    let _ = (MMAP_THRESHOLD_BYTES, TRIM_THRESHOLD_BYTES);
}
