//! Helpers shared by the engine's test modules (`crate::common`).

use gonio::formats::{read_bytes, ReadOptions};
use std::path::Path;

/// The path of a file under tests/data, as a command-line argument.
pub fn data(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(path)
        .display()
        .to_string()
}

/// A command's JSON output, parsed (the text in the panic message when it is not JSON).
pub fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// The bytes of a file under tests/data.
pub fn data_bytes(path: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(path),
    )
    .unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Reads damaged copies of each sample: cut at 400 places, and 400 copies with 1-4 header bytes
/// (the first 1400) overwritten by a fixed pseudo-random sequence. Each must give a map or a typed
/// error; a panic fails the calling test.
pub fn damaged_copies_never_panic(paths: &[&str]) {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for path in paths {
        let bytes = std::fs::read(path).unwrap();
        let step = (bytes.len() / 400).max(1);
        for cut in (0..bytes.len()).step_by(step) {
            let _ = read_bytes(&bytes[..cut], None, &ReadOptions::default());
        }
        for _ in 0..400 {
            let mut damaged = bytes.clone();
            let head = damaged.len().min(1400);
            for _ in 0..1 + next() % 4 {
                let at = (next() % head as u64) as usize;
                damaged[at] = next() as u8;
            }
            let _ = read_bytes(&damaged, None, &ReadOptions::default());
        }
    }
}

/// The message of a caught panic (`catch_unwind`'s payload).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// The engine tests' global allocator: the system's, noting per thread the largest single
/// allocation asked for while [`largest_allocation`] watches (so a test can show that a reader
/// refused a huge declared size before allocating it, without timing the read).
struct Watching;

thread_local! {
    /// The largest allocation on this thread since the watch began, or None when not watching.
    static LARGEST: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

fn note_allocation(size: usize) {
    let _ = LARGEST.try_with(|largest| {
        if let Some(so_far) = largest.get() {
            largest.set(Some(so_far.max(size)));
        }
    });
}

// SAFETY: every call is passed on unchanged to the system allocator.
unsafe impl std::alloc::GlobalAlloc for Watching {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        note_allocation(layout.size());
        // SAFETY: the caller's guarantees are the system allocator's.
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        note_allocation(layout.size());
        // SAFETY: as above.
        unsafe { std::alloc::System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        note_allocation(new_size);
        // SAFETY: as above.
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: as above.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Watching = Watching;

/// Runs `f` and returns its result with the largest single allocation it made on this thread,
/// in bytes.
pub fn largest_allocation<R>(f: impl FnOnce() -> R) -> (R, usize) {
    LARGEST.with(|largest| largest.set(Some(0)));
    let result = f();
    let largest = LARGEST.with(|largest| largest.replace(None)).unwrap_or(0);
    (result, largest)
}

/// Runs the gonio binary with `args`: (exit code, stdout, stderr).
pub fn gonio(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gonio"))
        .args(args)
        .output()
        .expect("run gonio");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `map` with x and y exchanged: point (i, j) becomes (j, i), and dx and dy swap (grooves along y
/// become grooves along x).
pub fn transposed(map: &gonio::surface::HeightMap) -> gonio::surface::HeightMap {
    let (nx, ny) = (map.nx(), map.ny());
    let heights = (0..nx)
        .flat_map(|i| (0..ny).map(move |j| map.get(i, j)))
        .collect();
    gonio::surface::HeightMap::new(ny, nx, map.dy(), map.dx(), heights).unwrap()
}
