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
    /// A Mitsuba 3 XML scene (`.xml`), read through its RON translation.
    Mitsuba,
}

impl SceneFormat {
    /// By extension; otherwise by content (`Scene(` or `(` first means RON, `<` XML).
    #[must_use]
    pub fn detect(path: &Path, text: &str) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some("ron") => Self::Ron,
            Some("nic") => Self::Legacy,
            Some("xml") => Self::Mitsuba,
            _ => {
                let body = text
                    .lines()
                    .map(str::trim)
                    .find(|l| !l.is_empty() && !l.starts_with("//") && !l.starts_with('#'))
                    .unwrap_or("");
                if body.starts_with("Scene") || body.starts_with('(') {
                    Self::Ron
                } else if body.starts_with('<') {
                    Self::Mitsuba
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
    load_scene_with(engine, path, &[])
}

/// Parses `-D NAME=VALUE` arguments.
pub fn parse_defines(args: &[String]) -> Result<Vec<(String, String)>> {
    args.iter()
        .map(|a| raystage_mitsuba::parse_define(a).map_err(|e| anyhow::anyhow!("{e}")))
        .collect()
}

/// [`load_scene`] with `-D` parameters (Mitsuba XML scenes only).
pub fn load_scene_with(
    engine: &mut Engine,
    path: &Path,
    defines: &[(String, String)],
) -> Result<Loaded> {
    let text = read_text(path)?;
    let format = SceneFormat::detect(path, &text);
    anyhow::ensure!(
        format == SceneFormat::Mitsuba || defines.is_empty(),
        "-D parameters apply to Mitsuba XML scenes only; {} is not one",
        path.display()
    );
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
        SceneFormat::Mitsuba => {
            // Through the same RON text `convert` writes, so both render the same image.
            let ron = mitsuba_ron(path, &text, defines, None)?;
            let scene = read_converted(engine, path, &ron)?;
            engine.set_scene(scene.world, scene.settings, Some(path));
        }
    }
    Ok(loaded)
}

/// The RON of Mitsuba scene `path` (text `text`), file paths relative to `out_dir` (`None`:
/// the scene's directory).
fn mitsuba_ron(
    path: &Path,
    text: &str,
    defines: &[(String, String)],
    out_dir: Option<PathBuf>,
) -> Result<String> {
    let options = raystage_mitsuba::Options {
        defines: defines.to_vec(),
        out_dir,
    };
    raystage_mitsuba::convert_str(text, path, &options).map_err(|e| match e {
        raystage_mitsuba::MitsubaError::Scene(d) => {
            anyhow::Error::new(crate::diagnostics::Labelled(d.to_string()))
        }
        other => anyhow::anyhow!(other.to_string()),
    })
}

/// Loads RON converted from Mitsuba scene `path`; its errors name the XML file.
fn read_converted(
    engine: &Engine,
    path: &Path,
    ron: &str,
) -> Result<raystage_engine::scene_file::LoadedScene> {
    let label = PathBuf::from(format!("{} (as RON)", path.display()));
    read_ron(engine, &label, ron).with_context(|| {
        format!(
            "{}: its RON translation does not load (a value raystage rejects, or a component \
             this build lacks)",
            path.display()
        )
    })
}

/// Converts a Mitsuba XML scene to RON text for a file at `out` (file paths relative to it),
/// checking that the result loads.
pub fn convert_mitsuba(
    input: &Path,
    out: &Path,
    defines: &[(String, String)],
    engine: &Engine,
) -> Result<String> {
    let text = read_text(input)?;
    let out_dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let ron = mitsuba_ron(input, &text, defines, Some(out_dir))?;
    read_converted(engine, input, &ron)?;
    Ok(ron)
}

fn read_ron(
    engine: &Engine,
    path: &Path,
    text: &str,
) -> Result<raystage_engine::scene_file::LoadedScene> {
    raystage_engine::scene_file::load(text, path, engine.registry()).map_err(|e| {
        anyhow::Error::new(crate::diagnostics::Labelled(
            crate::diagnostics::render_scene_error(&e, text),
        ))
    })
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
