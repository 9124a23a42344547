//! The one error type of every reader, and the warnings a reader collects on the way.
//!
//! Both print as `path:line: message`, the form compilers use, so editors and terminals make
//! the location clickable. A whole-file problem (a row count that does not match the mesh, a
//! file that cannot be read) prints as `path: message`.

use std::fmt;
use std::path::{Path, PathBuf};

/// A file that could not be read: where, what was expected and what was found, and a hint
/// when one helps (for example a file given in the place of another).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct FormatError {
    /// The file that was read (or the display name given for in-memory text).
    pub path: PathBuf,
    /// 1-based line; `None` for whole-file problems.
    pub line: Option<usize>,
    /// "expected ..., found ...".
    pub message: String,
    /// What the user can try, when we can guess it.
    pub hint: Option<String>,
}

impl FormatError {
    /// An error on one line of a file.
    pub fn at(path: &Path, line: usize, message: impl Into<String>) -> Self {
        FormatError {
            path: path.to_path_buf(),
            line: Some(line),
            message: message.into(),
            hint: None,
        }
    }

    /// An error about a whole file.
    pub fn whole_file(path: &Path, message: impl Into<String>) -> Self {
        FormatError {
            path: path.to_path_buf(),
            line: None,
            message: message.into(),
            hint: None,
        }
    }

    /// The same error with a hint.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_location(f, &self.path, self.line)?;
        f.write_str(&self.message)?;
        if let Some(hint) = &self.hint {
            write!(f, "\n  hint: {hint}")?;
        }
        Ok(())
    }
}

/// Something a reader accepted but the user may want to know about (a direction it normalised,
/// a bone missing from some frames, a material library it could not find).
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub message: String,
}

impl Warning {
    pub fn at(path: &Path, line: usize, message: impl Into<String>) -> Self {
        Warning {
            path: path.to_path_buf(),
            line: Some(line),
            message: message.into(),
        }
    }

    pub fn whole_file(path: &Path, message: impl Into<String>) -> Self {
        Warning {
            path: path.to_path_buf(),
            line: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_location(f, &self.path, self.line)?;
        f.write_str(&self.message)
    }
}

fn write_location(f: &mut fmt::Formatter<'_>, path: &Path, line: Option<usize>) -> fmt::Result {
    match line {
        Some(line) => write!(f, "{}:{line}: ", path.display()),
        None => write!(f, "{}: ", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displays_path_line_message_and_hint() {
        let error = FormatError::at(Path::new("a/b.asf"), 12, "expected a number, found `x`")
            .with_hint("try again");
        assert_eq!(
            error.to_string(),
            "a/b.asf:12: expected a number, found `x`\n  hint: try again"
        );
    }

    #[test]
    fn displays_path_and_message_without_a_line() {
        let error = FormatError::whole_file(Path::new("w.out"), "expected 3 rows, found 2");
        assert_eq!(error.to_string(), "w.out: expected 3 rows, found 2");
        let warning = Warning::at(Path::new("m.obj"), 3, "no normals");
        assert_eq!(warning.to_string(), "m.obj:3: no normals");
    }
}
