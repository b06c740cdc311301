//! A few seconds of the `fuzz/` targets in the normal suite: random bytes and mutated real
//! scenes into the legacy parser, the RON loader (then `link`) and the OBJ reader. Threshold:
//! no panic (errors are fine). The long runs are AFL++ (`fuzz/`, `docs/robustness.md`).

use std::path::{Path, PathBuf};

use raystage_legacy::SourceInfo;

use super::Rng;

/// Tokens worth splicing into scene text: extreme numbers and the formats' keywords.
const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "1e-400",
    "1e18",
    "1e19",
    "-0",
    "0",
    "4294967296",
    "-1",
    "1e30",
    "object:",
    "radius:",
    "origin:",
    "normal:",
    "resolution:",
    "camera-focus:",
    "vertices:",
    "recursion:",
    "supersample:",
    "sphere",
    "plane",
    "poly",
    "triangle",
    "light",
    "\"Sphere\"",
    "\"Plane\"",
    "\"Polygon\"",
    "\"Triangle\"",
    "\"Camera\"",
    "\"Light\"",
    "Some(",
    "None",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\n",
    "f ",
    "v ",
    "vt ",
    "vn ",
    "/",
    "//",
    "\"",
    "\\",
    "\u{0}",
    "\u{feff}",
    "é",
    "//comment\n",
    "/*",
    "*/",
];

fn corpus(ext: &str) -> Vec<Vec<u8>> {
    let root = crate::common::root();
    let mut dirs: Vec<PathBuf> = vec![
        root.join("scenes"),
        root.join("scenes/legacy"),
        root.join("scenes/extreme"),
    ];
    dirs.push(root.join("scenes/legacy/nineclicks2020"));
    let mut out = Vec::new();
    for d in dirs {
        let Ok(rd) = std::fs::read_dir(d) else {
            continue;
        };
        let mut files: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
        files.sort();
        for p in files {
            if p.extension().is_some_and(|e| e == ext)
                && let Ok(b) = std::fs::read(&p)
                && b.len() < 40_000
            {
                out.push(b);
            }
        }
    }
    assert!(!out.is_empty(), "no .{ext} seeds");
    out
}

/// One random mutation: flip, insert, delete, duplicate a span, or splice a token.
fn mutate(rng: &mut Rng, data: &mut Vec<u8>) {
    let len = data.len();
    let at = if len == 0 { 0 } else { rng.below(len + 1) };
    match rng.below(6) {
        0 if len > 0 => {
            let i = at.min(len - 1);
            data[i] ^= 1 << rng.below(8);
        }
        1 => data.insert(at, rng.next_u64() as u8),
        2 if len > 0 => {
            let end = (at + 1 + rng.below(16)).min(len);
            data.drain(at.min(len - 1)..end);
        }
        3 if len > 0 => {
            let start = rng.below(len);
            let end = (start + 1 + rng.below(64)).min(len);
            let span = data[start..end].to_vec();
            data.splice(at..at, span);
        }
        _ => {
            let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
            data.splice(at..at, t.iter().copied());
        }
    }
}

/// Runs `target` on `n` inputs: a third pure random bytes, the rest mutated seeds.
fn fuzz(seed: u64, seeds: &[Vec<u8>], n: usize, mut target: impl FnMut(&[u8])) {
    let mut rng = Rng(seed);
    for i in 0..n {
        let input = if i % 3 == 0 {
            (0..rng.below(300)).map(|_| rng.next_u64() as u8).collect()
        } else {
            let mut d = seeds[rng.below(seeds.len())].clone();
            for _ in 0..1 + rng.below(8) {
                mutate(&mut rng, &mut d);
            }
            d
        };
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target(&input)));
        if result.is_err() {
            let dir = crate::common::scratch(&format!("fuzz-crash-{seed}-{i}"));
            std::fs::write(dir.join("input"), &input).unwrap();
            panic!(
                "input {i} (seed {seed}) panicked; saved to {}",
                dir.display()
            );
        }
    }
}

#[test]
fn fuzz_legacy_parser_never_panics() {
    let origin = SourceInfo::new("fuzz.nic", "/nonexistent-raystage-fuzz-dir");
    fuzz(1, &corpus("nic"), 3000, |b| {
        let _ = raystage_legacy::parse_bytes(b, &origin);
    });
}

#[test]
fn fuzz_ron_loader_and_link_never_panic() {
    let mut engine = raystage_plugins::default_engine();
    let path = Path::new("/nonexistent-raystage-fuzz-dir/fuzz.ron");
    fuzz(2, &corpus("ron"), 1500, |b| {
        let Ok(text) = std::str::from_utf8(b) else {
            return;
        };
        if let Ok(scene) = raystage_engine::scene_file::load(text, path, engine.registry()) {
            engine.set_scene(scene.world, scene.settings, Some(path));
            let _ = engine.run_until("link");
        }
    });
}

#[test]
fn fuzz_obj_reader_never_panics() {
    fuzz(3, &corpus("obj"), 3000, |b| {
        let _ = raystage_legacy::parse_obj_str(&String::from_utf8_lossy(b), Path::new("f.obj"));
    });
}
