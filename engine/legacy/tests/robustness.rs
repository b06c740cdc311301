//! Hostile input never panics or hangs: random bytes, mutated real scenes, random OBJ text.

mod common;

use std::path::Path;

use common::legacy_dir;
use proptest::prelude::*;
use raystage_legacy::{SourceInfo, parse_bytes, parse_obj_str, parse_str};

fn scene3() -> String {
    std::fs::read_to_string(legacy_dir().join("scene3.nic")).unwrap()
}

/// Tokens that exercise every branch: commands, comment markers, odd numbers.
const PIECES: &[&str] = &[
    "resolution:",
    "camera-focus:",
    "object:",
    "sphere",
    "triangle",
    "poly",
    "light",
    "plane",
    "vert:",
    "vert1:",
    "normal:",
    "radius:",
    "texture:",
    "image",
    "image:",
    "obj:",
    "cube.obj",
    "earth2.ppm",
    "/*",
    "*/",
    "//",
    "#",
    "nan",
    "inf",
    "1e39",
    "-0",
    "0",
    "1",
    "2.5",
    ".5",
    "-.5e1",
    "\r\n",
    "\n",
    " ",
    "\t",
    ":",
    "é",
    "\u{0}",
    "257",
    "4294967296",
    "color:",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let _ = parse_bytes(&bytes, &SourceInfo::new("r.nic", legacy_dir()));
    }

    #[test]
    fn mutated_scenes_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0..3usize, any::<prop::sample::Index>()), 1..12)
    ) {
        let mut text = scene3().into_bytes();
        for (at, op, piece) in edits {
            let piece = PIECES[piece.index(PIECES.len())].as_bytes();
            let i = at.index(text.len() + 1);
            match op {
                0 => { text.splice(i..i, piece.iter().copied()); }
                1 => { if i < text.len() { text.remove(i); } }
                _ => { let j = (i + piece.len()).min(text.len()); text.splice(i..j, piece.iter().copied()); }
            }
        }
        let result = parse_bytes(&text, &SourceInfo::new("m.nic", legacy_dir()));
        if let Err(e) = result {
            // Every message renders, and stays short per diagnostic.
            for d in e.diagnostics() {
                prop_assert!(d.to_string().len() < 2000);
            }
        }
    }

    #[test]
    fn random_token_soup_never_panics(picks in proptest::collection::vec(any::<prop::sample::Index>(), 0..200)) {
        let text: String = picks.iter().map(|p| PIECES[p.index(PIECES.len())]).collect::<Vec<_>>().join(" ");
        let _ = parse_str(&text, &SourceInfo::new("s.nic", legacy_dir()));
        let _ = parse_obj_str(&text, Path::new("s.obj"));
    }

    #[test]
    fn random_obj_never_panics(lines in proptest::collection::vec(
        prop_oneof![
            Just("v 0 0 0".to_string()),
            "v [-0-9.e ]{0,20}",
            "vt [-0-9. ]{0,10}",
            "f [-0-9/ ]{0,24}",
            "[a-z#]{0,3} .{0,10}",
        ], 0..40)) {
        let _ = parse_obj_str(&lines.join("\n"), Path::new("r.obj"));
    }
}
