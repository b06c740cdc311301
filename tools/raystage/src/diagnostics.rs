//! Human-readable error messages that quote the offending line.

use raystage_engine::SceneError;

/// Errors already rendered with their own severity labels (`error: ...`, rustc style, one or
/// several): the CLI prints them as they are, without prefixing another `error:`.
#[derive(Debug)]
pub struct Labelled(pub String);

impl std::fmt::Display for Labelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Labelled {}

/// How the CLI shows `e`: labelled diagnostics as they are, anything else after `error: `
/// (with its chain of causes).
#[must_use]
pub fn cli_message(e: &anyhow::Error) -> String {
    match e.downcast_ref::<Labelled>() {
        Some(l) if e.chain().count() == 1 => l.0.clone(),
        _ => format!("error: {e:#}"),
    }
}

/// `error` with the source line and a caret under the column, rustc style (the one
/// rendering every scene format's errors share: [`raystage_core::snippet`]).
#[must_use]
pub fn render_scene_error(e: &SceneError, text: &str) -> String {
    match e {
        SceneError::Parse {
            path,
            line,
            column,
            message,
        } => {
            let src = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
            let (line_text, highlight) =
                raystage_core::snippet::excerpt(src, column.saturating_sub(1), 1);
            let location = format!("{}:{line}:{column}", path.display());
            raystage_core::snippet::Snippet {
                severity: "error",
                message,
                location: &location,
                line: u32::try_from(*line).unwrap_or(u32::MAX),
                line_text: &line_text,
                highlight,
                help: None,
            }
            .to_string()
        }
        other => format!("error: {other}"),
    }
}
