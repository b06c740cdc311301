//! Human-readable error messages that quote the offending line.

use raystage_engine::SceneError;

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
