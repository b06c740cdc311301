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

/// `error` with the source line and a caret under the column, rustc style.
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
            let shown: String = src.chars().take(200).collect();
            let gutter = line.to_string().len();
            let caret_at = column.saturating_sub(1).min(shown.chars().count());
            format!(
                "{message}\n{:gutter$}--> {}:{line}:{column}\n{:gutter$} |\n{line} | {shown}\n{:gutter$} | {}^",
                "",
                path.display(),
                "",
                "",
                " ".repeat(caret_at),
            )
        }
        other => other.to_string(),
    }
}
