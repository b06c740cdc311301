//! Loads a scene file into an engine, choosing the format by extension or content.

use std::path::Path;

use anyhow::{Context, Result};
use raystage_engine::Engine;

/// Scene file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// RON world (`.ron`).
    Ron,
    /// The legacy `.nic` text format.
    Legacy,
}

impl SceneFormat {
    /// By extension; otherwise by content (`Scene(` or `(` first means RON).
    #[must_use]
    pub fn detect(path: &Path, text: &str) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some("ron") => Self::Ron,
            Some("nic") => Self::Legacy,
            _ => {
                let body = text
                    .lines()
                    .map(str::trim)
                    .find(|l| !l.is_empty() && !l.starts_with("//") && !l.starts_with('#'))
                    .unwrap_or("");
                if body.starts_with("Scene") || body.starts_with('(') {
                    Self::Ron
                } else {
                    Self::Legacy
                }
            }
        }
    }
}

/// Loads `path` into `engine` (replacing its world and settings).
pub fn load_scene(engine: &mut Engine, path: &Path) -> Result<SceneFormat> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a text file (invalid UTF-8 at byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })?;
    let format = SceneFormat::detect(path, &text);
    match format {
        SceneFormat::Ron => engine
            .load_scene_str(&text, path)
            .map_err(|e| anyhow::anyhow!(crate::diagnostics::render_scene_error(&e, &text)))?,
        SceneFormat::Legacy => anyhow::bail!(
            "{}: legacy .nic scenes are not supported by this build yet",
            path.display()
        ),
    }
    Ok(format)
}
