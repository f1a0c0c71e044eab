//! Diagnostics: errors and warnings about the input, with the place in the
//! input they refer to.

use std::fmt;
use std::path::PathBuf;

/// Where in an input file something is: 1-based line and column (0 = unknown).
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// The input file.
    pub file: PathBuf,
    /// 1-based line number, or 0 when unknown.
    pub line: u32,
    /// 1-based column number (in characters), or 0 when unknown.
    pub column: u32,
}

impl Location {
    /// A location in `file` at the given 1-based `line` and `column`.
    pub fn new(file: impl Into<PathBuf>, line: u32, column: u32) -> Self {
        Location { file: file.into(), line, column }
    }

    /// A location that names only a file (line and column unknown).
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Location::new(file, 0, 0)
    }
}

impl fmt::Display for Location {
    /// `file:line:column`, `file:line` when the column is unknown, or just
    /// `file` when the line is unknown.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line != 0 {
            write!(f, ":{}", self.line)?;
            if self.column != 0 {
                write!(f, ":{}", self.column)?;
            }
        }
        Ok(())
    }
}

/// An error or warning about the input, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Where the problem is, when known.
    pub location: Option<Location>,
    /// What the problem is.
    pub message: String,
}

/// The error type of fallible operations on input.
pub type Error = Diagnostic;

/// `Result` with [`Error`] as the error type.
pub type Result<T> = std::result::Result<T, Error>;

impl Diagnostic {
    /// A diagnostic without a location.
    pub fn new(message: impl Into<String>) -> Self {
        Diagnostic { location: None, message: message.into() }
    }

    /// A diagnostic at `location`.
    pub fn at(location: Location, message: impl Into<String>) -> Self {
        Diagnostic { location: Some(location), message: message.into() }
    }

    /// Sets the location to `loc` unless the diagnostic already has one.
    pub fn with_location(mut self, loc: Location) -> Self {
        if self.location.is_none() {
            self.location = Some(loc);
        }
        self
    }
}

impl fmt::Display for Diagnostic {
    /// `file:line:column: message`, `file: message` when the line is
    /// unknown, or just `message` without a location.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{}: {}", loc, self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for Diagnostic {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_forms() {
        let d = Diagnostic::at(Location::new("a.xml", 3, 7), "bad");
        assert_eq!(d.to_string(), "a.xml:3:7: bad");
        let d = Diagnostic::at(Location::file("a.xml"), "bad");
        assert_eq!(d.to_string(), "a.xml: bad");
        let d = Diagnostic::at(Location::new("a.xml", 3, 0), "bad");
        assert_eq!(d.to_string(), "a.xml:3: bad");
        assert_eq!(Diagnostic::new("bad").to_string(), "bad");
    }

    #[test]
    fn with_location_only_sets_missing() {
        let d = Diagnostic::new("x").with_location(Location::new("a", 1, 2));
        assert_eq!(d.location, Some(Location::new("a", 1, 2)));
        let d = d.with_location(Location::new("b", 5, 6));
        assert_eq!(d.location, Some(Location::new("a", 1, 2)));
    }
}
