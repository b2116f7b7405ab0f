//! Errors in a URDF file or in the choice of its joints.

use crate::desc::{DescError, ErrorKind, Span};

/// Where an error belongs: a place in the URDF text, or one of the joint names the user
/// chose (the `[urdf]` table's `passive` and `active`, or the command line's options).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Where {
    /// Byte range in the URDF text.
    Urdf(Span),
    /// The passive joint's name.
    Passive,
    /// The active joint name at this index.
    Active(usize),
}

/// An error in a URDF file or in the joints chosen from it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct UrdfError {
    /// What went wrong, as for a description's errors.
    pub kind: ErrorKind,
    /// Where it belongs: placed in the URDF or in the description by [`UrdfError::locate`].
    pub at: Where,
    /// What is wrong.
    pub message: String,
    /// One line on how to fix it.
    pub hint: String,
    /// Whether the located error may show the URDF's text (not for a file that is not XML,
    /// which may be anything: `/etc/passwd`, a process's environment).
    pub echo: bool,
}

impl UrdfError {
    pub(crate) fn new(
        kind: ErrorKind,
        at: Where,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> UrdfError {
        UrdfError {
            kind,
            at,
            message: message.into(),
            hint: hint.into(),
            echo: true,
        }
    }

    /// The same error, located without the URDF's text.
    pub(crate) fn without_text(mut self) -> UrdfError {
        self.echo = false;
        self
    }

    /// The error located in the URDF file `path` with text `text`; errors about the chosen
    /// joints are placed at `choice` (a span of `choice_text`, from `choice_path`) when given,
    /// else at the start of the URDF.
    pub fn locate(&self, path: &str, text: &str, choice: Option<(&str, &str, Span)>) -> DescError {
        let text = if self.echo { text } else { "" };
        match (self.at, choice) {
            (Where::Urdf(span), _) => {
                DescError::new(self.kind, path, text, span, &self.message, &self.hint)
            }
            (_, Some((cpath, ctext, span))) => {
                DescError::new(self.kind, cpath, ctext, span, &self.message, &self.hint)
            }
            (_, None) => DescError::new(
                self.kind,
                path,
                text,
                Span::default(),
                &self.message,
                &self.hint,
            ),
        }
    }
}
