//! Helpers shared by the engine's test modules (`crate::common`).

use gonio::formats::{read_bytes, ReadOptions};
use std::path::Path;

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
