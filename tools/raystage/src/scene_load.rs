//! Loads a scene file into an engine, choosing the format by extension or content.

use std::path::{Path, PathBuf};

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

/// What loading found besides the scene.
#[derive(Debug, Default)]
pub struct Loaded {
    /// The format it was read as.
    pub format: Option<SceneFormat>,
    /// Warnings to show the user (legacy files: ignored lines, properties with no effect;
    /// RON files: a deprecated version).
    pub warnings: Vec<String>,
    /// Legacy `output:` log: the render appends the primitive count and render time to it.
    pub log_file: Option<PathBuf>,
}

fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        anyhow::bail!(
            "{}: not a text file (NUL byte at offset {at})",
            path.display()
        );
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a text file (invalid UTF-8 at byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// Parses a legacy file, turning its diagnostics into one readable error (rustc style:
/// each with its label, a blank line between, the count at the end when several).
pub fn parse_legacy(path: &Path) -> Result<raystage_legacy::LegacyScene> {
    raystage_legacy::parse_file(path).map_err(|e| match e {
        raystage_legacy::LegacyError::Parse(ref d) if !d.is_empty() => {
            anyhow::Error::new(crate::diagnostics::Labelled(e.to_string()))
        }
        other => anyhow::anyhow!(other.to_string()),
    })
}

/// Loads `path` into `engine` (replacing its world and settings).
pub fn load_scene(engine: &mut Engine, path: &Path) -> Result<Loaded> {
    let text = read_text(path)?;
    let format = SceneFormat::detect(path, &text);
    let mut loaded = Loaded {
        format: Some(format),
        ..Loaded::default()
    };
    match format {
        SceneFormat::Ron => {
            let scene = read_ron(engine, path, &text)?;
            loaded.warnings = scene
                .warnings
                .iter()
                .map(|w| format!("warning: {}: {w}", path.display()))
                .collect();
            engine.set_scene(scene.world, scene.settings, Some(path));
        }
        SceneFormat::Legacy => {
            let scene = parse_legacy(path)?;
            loaded.warnings = scene.warnings.iter().map(ToString::to_string).collect();
            loaded.log_file = scene.output_log.as_ref().map(PathBuf::from);
            let dir = path.parent().unwrap_or(Path::new(""));
            let imported = crate::legacy_import::import(&scene, dir);
            engine.set_scene(imported.world, imported.settings, Some(path));
        }
    }
    Ok(loaded)
}

fn read_ron(
    engine: &Engine,
    path: &Path,
    text: &str,
) -> Result<raystage_engine::scene_file::LoadedScene> {
    raystage_engine::scene_file::load(text, path, engine.registry())
        .map_err(|e| anyhow::anyhow!(crate::diagnostics::render_scene_error(&e, text)))
}

/// Rewrites a RON scene of any version this build reads as the current version, for a file
/// at `out`. Comments are not carried over; image and mesh paths stay as written, so `out`
/// must be beside `input` when the scene has any.
pub fn convert_ron(input: &Path, out: &Path, engine: &Engine) -> Result<String> {
    let text = read_text(input)?;
    let scene = read_ron(engine, input, &text)?;
    let in_dir = input.parent().unwrap_or(Path::new(""));
    let out_dir = out.parent().unwrap_or(Path::new(""));
    anyhow::ensure!(
        out_dir == in_dir
            || !scene.world.iter().any(|e| {
                e.has::<raystage_textures::Image>() || e.has::<raystage_shapes::Mesh>()
            }),
        "write the converted file beside {} (it references files by relative path)",
        input.display()
    );
    let header = format!(
        "{} as scene version {} (by `raystage convert`)",
        input.display(),
        raystage_engine::scene_file::SCENE_VERSION
    );
    raystage_engine::scene_file::write(
        &scene.world,
        &scene.settings,
        engine.registry(),
        &header,
        &[],
    )
    .map_err(|e| anyhow::anyhow!("cannot write RON: {e}"))
}

/// Converts a legacy scene to RON text for a file at `out` (image paths relative to it).
pub fn convert_legacy(input: &Path, out: &Path, engine: &Engine) -> Result<String> {
    let scene = parse_legacy(input)?;
    let out_dir = out.parent().unwrap_or(Path::new(""));
    // Paths resolved by the parser are relative to the input's directory; re-root them.
    let in_dir = input.parent().unwrap_or(Path::new(""));
    let imported = crate::legacy_import::import(&scene, in_dir);
    if out_dir != in_dir {
        // Image paths inside the input's directory were written relative to it; they stay
        // valid only if the RON lands in the same directory.
        anyhow::ensure!(
            !imported
                .world
                .iter()
                .any(|e| e.has::<raystage_textures::Image>()),
            "write the converted file beside {} (it references images by relative path)",
            input.display()
        );
    }
    let header = imported.header.join("\n");
    raystage_engine::scene_file::write(
        &imported.world,
        &imported.settings,
        engine.registry(),
        &header,
        &imported.comments,
    )
    .map_err(|e| anyhow::anyhow!("cannot write RON: {e}"))
}
