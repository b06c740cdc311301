//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use raystage_legacy::{LegacyError, LegacyScene, SourceInfo, parse_str};

/// The folder of the original's scene files. The ONE place that knows where it lives:
/// the repository copy `scenes/legacy` first, then the shared folder.
pub fn legacy_dir() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let candidates = [
        manifest.join("../../scenes/legacy"),
        PathBuf::from("/work/shared/legacy"),
        manifest.join("../../../shared/legacy"),
    ];
    candidates
        .iter()
        .find(|p| p.join("scene3.nic").is_file())
        .cloned()
        .unwrap_or_else(|| panic!("legacy scene folder not found; tried {candidates:?}"))
}

/// The folder of the test meshes (bunny, spot, teapot), next to the legacy folder.
pub fn meshes_dir() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let candidates = [
        manifest.join("../../scenes/meshes"),
        legacy_dir().join("../meshes"),
        PathBuf::from("/work/shared/meshes"),
    ];
    candidates
        .iter()
        .find(|p| p.join("stanford-bunny.obj").is_file())
        .cloned()
        .unwrap_or_else(|| panic!("mesh folder not found; tried {candidates:?}"))
}

/// Parses in-memory text named `t.nic`, paths relative to the legacy folder.
pub fn parse(text: &str) -> Result<LegacyScene, LegacyError> {
    parse_str(text, &SourceInfo::new("t.nic", legacy_dir()))
}

/// A minimal valid header, 2 lines.
pub const HEADER: &str = "resolution: 64 48 256\ncamera-focus: 0 1 0\n";

/// Parses `HEADER` + `body` and returns the first error; panics if it parsed.
pub fn first_error(text: &str) -> raystage_legacy::Diagnostic {
    match parse(text) {
        Ok(s) => panic!("expected an error, parsed: {s:?}"),
        Err(e) => match e.diagnostics().first() {
            Some(d) => d.clone(),
            None => panic!("expected a parse error, got {e}"),
        },
    }
}

/// Asserts the first error of `text` is at `line:column` and mentions `phrase`.
#[track_caller]
pub fn assert_error(
    text: &str,
    line: u32,
    column: u32,
    phrase: &str,
) -> raystage_legacy::Diagnostic {
    let d = first_error(text);
    assert_eq!(
        (d.location.line, d.location.column),
        (line, column),
        "wrong position for:\n{d}"
    );
    assert!(d.message.contains(phrase), "message lacks {phrase:?}:\n{d}");
    d
}

/// Parses `text` successfully and returns the warnings' messages.
#[track_caller]
pub fn warnings(text: &str) -> Vec<String> {
    match parse(text) {
        Ok(s) => s.warnings.iter().map(|w| w.message.clone()).collect(),
        Err(e) => panic!("expected success, got:\n{e}"),
    }
}
