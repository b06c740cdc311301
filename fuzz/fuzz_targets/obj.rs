//! The Wavefront OBJ reader on arbitrary text (lossily decoded, as `read_obj` does).

use std::path::Path;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let text = String::from_utf8_lossy(data);
        let _ = raystage_legacy::parse_obj_str(&text, Path::new("fuzz.obj"));
    });
}
