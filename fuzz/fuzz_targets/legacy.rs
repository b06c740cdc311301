//! The legacy `.nic` parser on arbitrary bytes: it may reject them, never panic, hang or
//! allocate without bound.
//!
//! `image:`/`obj:` names resolve against a directory that does not exist, so no file is
//! read (the OBJ reader has its own target).

use raystage_legacy::{SourceInfo, parse_bytes};

fn main() {
    let origin = SourceInfo::new("fuzz.nic", "/nonexistent-raystage-fuzz-dir");
    afl::fuzz!(|data: &[u8]| {
        let _ = parse_bytes(data, &origin);
    });
}
