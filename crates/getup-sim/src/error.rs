use std::path::PathBuf;

/// Everything that can go wrong when loading a robot or running its world.
/// Each variant names the file and, where there is one, the field.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a valid robot spec: {message}")]
    Parse { file: PathBuf, message: String },
    #[error("{file}: field `{field}`: {message} (fields: docs/robots.md)")]
    Field {
        file: PathBuf,
        field: String,
        message: String,
    },
    #[error("{file}: MuJoCo could not load the model: {message}")]
    Model { file: PathBuf, message: String },
    /// MuJoCo loaded the model, and getup cannot use it as it is.
    #[error("{file}: {message} (see docs/robots.md)")]
    Unusable { file: PathBuf, message: String },
    #[error("no robot named `{name}` in {searched}")]
    UnknownRobot { name: String, searched: String },
}

impl SimError {
    pub(crate) fn field(
        file: &std::path::Path,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        SimError::Field {
            file: file.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, SimError>;
