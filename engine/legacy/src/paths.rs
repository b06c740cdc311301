//! Resolution of file names written in scene files.

use std::path::{Path, PathBuf};

/// Resolves `name` (as written in a scene) relative to the scene's directory first, then the
/// current working directory (where the original program looked). An absolute name is only
/// tried as is. Returns the first candidate that is an existing file, or every candidate tried.
pub fn resolve(name: &str, scene_dir: &Path) -> Result<PathBuf, Vec<PathBuf>> {
    let raw = Path::new(name);
    let mut tried: Vec<PathBuf> = Vec::new();
    if raw.is_absolute() {
        tried.push(raw.to_path_buf());
    } else {
        tried.push(scene_dir.join(raw));
        // Name the working-directory candidate absolutely so the error is unambiguous.
        let cwd = std::env::current_dir().map_or_else(|_| raw.to_path_buf(), |d| d.join(raw));
        if !tried.iter().any(|t| same_place(t, &cwd)) {
            tried.push(cwd);
        }
    }
    match tried.iter().find(|p| p.is_file()) {
        Some(found) => Ok(found.clone()),
        None => Err(tried),
    }
}

fn same_place(a: &Path, b: &Path) -> bool {
    a == b
        || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
        || matches!((std::path::absolute(a), std::path::absolute(b)), (Ok(x), Ok(y)) if x == y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_names_both_places() {
        let dir = std::env::temp_dir().join("raystage-legacy-paths-test");
        let tried = resolve("no-such-file.ppm", &dir).unwrap_err();
        assert_eq!(tried.len(), 2);
        assert_eq!(tried[0], dir.join("no-such-file.ppm"));
        assert!(tried[1].ends_with("no-such-file.ppm"));
    }

    #[test]
    fn finds_relative_to_scene_dir() {
        let here = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(
            resolve("Cargo.toml", here).unwrap(),
            here.join("Cargo.toml")
        );
    }
}
