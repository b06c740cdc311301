//! The short proptest version of the fuzz targets in `fuzz/` (AFL++), run in every test run:
//! random bytes and mutated real scenes into the legacy parser, the RON loader and the OBJ
//! reader. The property is "never panics": every input gives a value or a typed error.

use std::path::Path;

use proptest::prelude::*;

const LEGACY: &str = include_str!("../../scenes/legacy/scene3.nic");
const RON: &str = include_str!("../../scenes/spheres.ron");
const OBJ: &str = include_str!("../../scenes/legacy/cube.obj");

/// `base` with a byte range replaced by `insert` (a mutation that keeps most of the structure).
fn splice(base: &str, at: usize, cut: usize, insert: &[u8]) -> Vec<u8> {
    let b = base.as_bytes();
    let at = at % (b.len() + 1);
    let end = (at + cut).min(b.len());
    let mut v = b[..at].to_vec();
    v.extend_from_slice(insert);
    v.extend_from_slice(&b[end..]);
    v
}

fn legacy(bytes: &[u8]) {
    let origin = raystage_legacy::SourceInfo::new("fuzz.nic", "scenes/legacy");
    let _ = raystage_legacy::parse_bytes(bytes, &origin);
}

fn ron(bytes: &[u8]) {
    if let Ok(text) = std::str::from_utf8(bytes) {
        let e = raystage_plugins::default_engine();
        let _ = raystage_engine::scene_file::load(text, Path::new("fuzz.ron"), e.registry());
    }
}

fn obj(bytes: &[u8]) {
    if let Ok(text) = std::str::from_utf8(bytes) {
        let _ = raystage_legacy::obj::parse_obj_str(text, Path::new("fuzz.obj"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        legacy(&bytes);
        ron(&bytes);
        obj(&bytes);
    }

    #[test]
    fn mutated_scenes_never_panic(
        at in 0usize..2000, cut in 0usize..40,
        insert in proptest::collection::vec(prop_oneof![
            Just(b'('), Just(b')'), Just(b'['), Just(b']'), Just(b':'), Just(b','), Just(b'-'),
            Just(b'e'), Just(b'9'), Just(b'.'), Just(b' '), Just(b'\n'), Just(b'"'), any::<u8>()
        ], 0..24),
    ) {
        legacy(&splice(LEGACY, at, cut, &insert));
        ron(&splice(RON, at, cut, &insert));
        obj(&splice(OBJ, at, cut, &insert));
    }
}
