//! Typed errors of the engine. The CLI prints them; nothing here panics on bad input.

use std::path::PathBuf;

/// A scene file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Syntax, unknown component or field, wrong type, or an invalid value.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// File.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong and what would be right.
        message: String,
    },
    /// A semantic problem found after parsing (e.g. no camera).
    #[error("{path}: {message}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// What is wrong and what would be right.
        message: String,
    },
}

/// A stage failed.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct StageError {
    /// What went wrong.
    pub message: String,
}

impl StageError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// Running the engine failed.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A stage returned an error.
    #[error("stage `{stage}` failed: {cause}")]
    Stage {
        /// Stage name.
        stage: &'static str,
        /// What the stage reported (in the message, not as a source, so chains print it once).
        cause: StageError,
    },
    /// `run_until` named a stage that is not registered.
    #[error("no stage named `{0}`; `raystage stages` lists them")]
    UnknownStage(String),
    /// `run_until` named a stage that the plan skips.
    #[error("stage `{name}` does not run for this scene: {reason}")]
    StageSkipped {
        /// Stage name.
        name: String,
        /// Why the plan skips it.
        reason: String,
    },
    /// Settings that make rendering impossible.
    #[error("invalid settings: {0}")]
    Settings(String),
}
