//! Errors located in a description file.

use super::Span;
use std::fmt;

/// What went wrong, by kind (tests match on this; the message says the rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Not valid TOML, or not valid expression syntax.
    Syntax,
    /// An identifier that names nothing declared.
    UnknownIdentifier,
    /// A function name that the language does not have.
    UnknownFunction,
    /// A coordinate where only parameters may appear (lumped parameters, masses), or the reverse.
    WrongKindOfName,
    /// The same name declared twice.
    DuplicateName,
    /// A required table or key is absent.
    MissingBlock,
    /// A matrix or vector of the wrong size.
    WrongSize,
    /// A key or value of the wrong type, or an unknown key.
    InvalidValue,
    /// A full `M11` that is not symmetric.
    NotSymmetric,
    /// `M` is not positive definite at some sampled state.
    NotPositiveDefinite,
    /// `M` or `F` is not `2 pi`-periodic in the passive coordinate (Assumption 1).
    NotPeriodic,
    /// An input past a documented size limit (expression depth, file size, model size).
    TooLarge,
    /// A `[control]` table inconsistent with the model: an upright that is not an equilibrium
    /// or whose linearization is not controllable, an energy target that is not `F(upright)`.
    Convention,
}

/// An error in a description, with its file, line, column and the offending text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct DescError {
    /// What went wrong, for callers and tests to match on.
    pub kind: ErrorKind,
    /// The file, as given.
    pub path: String,
    /// 1-based line of the start of the offending text.
    pub line: usize,
    /// 1-based column (in characters) of the start of the offending text.
    pub column: usize,
    /// The offending text itself.
    pub snippet: String,
    /// The whole source line, for display.
    pub source_line: String,
    /// What is wrong.
    pub message: String,
    /// One line on how to fix it.
    pub hint: String,
}

impl DescError {
    /// Builds an error at `span` of `text` (the whole source of `path`).
    pub fn new(
        kind: ErrorKind,
        path: &str,
        text: &str,
        span: Span,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> DescError {
        let mut start = span.start.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let mut end = span.end.clamp(start, text.len());
        while !text.is_char_boundary(end) {
            end += 1;
        }
        // A bare CR ends a line too, so that such a file is still located by line.
        let is_break = |c: char| c == '\n' || c == '\r';
        let line_start = text[..start].rfind(is_break).map_or(0, |i| i + 1);
        let line_end = text[start..]
            .find(is_break)
            .map_or(text.len(), |i| start + i);
        let line = text[..start].matches('\n').count() + text[..start].matches('\r').count()
            - text[..start].matches("\r\n").count()
            + 1;
        let column = text[line_start..start].chars().count() + 1;
        DescError {
            kind,
            path: path.to_string(),
            line,
            column,
            snippet: text[start..end].to_string(),
            source_line: text[line_start..line_end].to_string(),
            message: {
                // Some TOML errors (a control character, a bare CR) come without words.
                let m: String = message.into();
                if m.trim().is_empty() {
                    let c = text[start..].chars().next();
                    match c {
                        Some(c) if c.is_control() => {
                            format!("invalid character U+{:04X} here", u32::from(c))
                        }
                        _ => "invalid syntax here".to_string(),
                    }
                } else {
                    m
                }
            },
            hint: hint.into(),
        }
    }
}

impl fmt::Display for DescError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "error: {}", self.message)?;
        writeln!(f, "  --> {}:{}:{}", self.path, self.line, self.column)?;
        let num = self.line.to_string();
        let pad = " ".repeat(num.len());
        writeln!(f, "{pad} |")?;
        writeln!(f, "{num} | {}", self.source_line)?;
        let width = self
            .snippet
            .lines()
            .next()
            .map_or(1, |l| l.chars().count().max(1));
        writeln!(
            f,
            "{pad} | {}{}",
            " ".repeat(self.column - 1),
            "^".repeat(width)
        )?;
        write!(f, "{pad} = hint: {}", self.hint)
    }
}
