//! The one error shape of every scenario check: a dotted field path, what
//! is wrong with it and, once the scenario text is known, its line.

/// A value that fails its check, named by its dotted path in the scenario
/// (`controller.k1`, `fault.2.loss`, `robot.chain.link.3.mass`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field; empty when the error has no field (a TOML
    /// syntax error).
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// 1-based line in the scenario file, once known.
    pub line: Option<usize>,
}

impl FieldError {
    /// An error about the field at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError { path: path.into(), message: message.into(), line: None }
    }

    /// The same error under `prefix` (`joint` → `fault.2.joint`).
    pub fn under(mut self, prefix: &str) -> Self {
        self.path = if self.path.is_empty() { prefix.to_string() } else { format!("{prefix}.{}", self.path) };
        self
    }

    /// The same error at `line`.
    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.path.is_empty() { f.write_str(&self.message) } else { write!(f, "{}: {}", self.path, self.message) }
    }
}

impl std::error::Error for FieldError {}
