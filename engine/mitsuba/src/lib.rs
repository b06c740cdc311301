//! Reads a subset of Mitsuba 3's XML scene format and writes it as raystage's RON scene text
//! (scene version 2), so that `raystage render scene.xml` and the RON that
//! `raystage convert scene.xml` writes are the same scene.
//!
//! The subset (see `docs/mitsuba.md`): `<scene version="3.x">`, `<default>` with `$name`
//! parameters (overridden by `-D name=value`), `<integrator type="path">`, `<sensor
//! type="perspective">` with `<film type="hdrfilm">`, `<rfilter type="box">` and an
//! `independent` or `stratified` `<sampler>`, the BSDFs `diffuse`, `twosided`, `conductor`,
//! `roughconductor`, `dielectric`, `thindielectric`, the textures `bitmap` and
//! `checkerboard`, the shapes `rectangle`, `cube`, `sphere`, `obj`, and the emitters `area`,
//! `point`, `constant`, `envmap`. Anything else is an [`MitsubaError`] with the file, line and
//! column, naming the element and what is supported: never a silent approximation.
//!
//! ```
//! let xml = r#"<scene version="3.0.0">
//!   <sensor type="perspective">
//!     <float name="fov" value="40"/>
//!     <film type="hdrfilm"><rfilter type="box"/></film>
//!   </sensor>
//!   <shape type="sphere"/>
//! </scene>"#;
//! let ron = raystage_mitsuba::convert_str(xml, "s.xml".as_ref(), &Default::default()).unwrap();
//! assert!(ron.contains(r#""Sphere": (center: (0, 0, 0), radius: 1)"#));
//! ```

mod convert;
mod doc;
mod error;
mod material;
mod plugin;
mod ron;
mod sensor;
mod shape;
mod transform;
mod values;

use std::path::{Path, PathBuf};

pub use error::{Diagnostic, ErrorKind, Location, MitsubaError};

/// How to convert.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `-D name=value` parameters: they override the scene's `<default>`s.
    pub defines: Vec<(String, String)>,
    /// The directory the RON will be read from: file paths are written relative to it.
    /// `None`: the scene file's own directory (the paths stay as written).
    pub out_dir: Option<PathBuf>,
}

/// Parses a `-D` argument `name=value`.
pub fn parse_define(arg: &str) -> Result<(String, String), MitsubaError> {
    match arg.split_once('=') {
        Some((k, v))
            if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') =>
        {
            Ok((k.to_string(), v.to_string()))
        }
        _ => Err(MitsubaError::Define {
            message: format!("-D `{arg}`: expected NAME=VALUE (NAME of letters, digits, _)"),
        }),
    }
}

/// Converts the scene file at `path` to RON text.
pub fn convert_file(path: &Path, options: &Options) -> Result<String, MitsubaError> {
    let text = std::fs::read_to_string(path).map_err(|source| MitsubaError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    convert_str(&text, path, options)
}

/// Converts scene text; `path` names it in messages and relative file paths resolve against
/// its directory.
pub fn convert_str(text: &str, path: &Path, options: &Options) -> Result<String, MitsubaError> {
    let src = error::Source {
        file: path.to_path_buf(),
        text,
    };
    let doc = doc::parse(&src, &options.defines)?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    convert::scene(&src, &doc, dir, options.out_dir.clone())
}

#[cfg(test)]
mod tests;
