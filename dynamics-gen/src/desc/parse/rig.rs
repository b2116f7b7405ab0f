//! The optional `[rig]` table: the rig the system's plain runs are on, in the keys of
//! `--rig` (docs/guide/rig.md), checked here by the same parser the command line uses
//! (`dynamics_api::rig::Rig`), so a bad value is located in the description.
//!
//! ```toml
//! [rig]
//! rate = 1000                 # Hz
//! encoder = 2048              # counts per revolution, one for every joint or one each
//! delay = 1                   # samples
//! velocity = "observer"       # "exact", "diff" or "observer"
//! travel = [[-2.0, 2.0]]      # per active joint, [lower, upper] (rad or m), or "free"
//! ```
//!
//! A URDF's `<limit lower upper>` on a revolute or prismatic active joint gives that joint's
//! travel on every rig of the system (`--rig` or this table), unless `travel` is given here.

use super::{span, Cx, Result, Table};
use crate::desc::{ErrorKind, RigDesc, Span};
use dynamics_api::rig::Rig;

/// A `[rig]` value as `--rig`'s text: numbers as written, `true`/`false` as on/off, lists
/// joined by commas, a `[lower, upper]` pair as `lower:upper`; `None` for anything else.
fn word(v: &toml::Value) -> Option<String> {
    Some(match v {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Boolean(b) => if *b { "on" } else { "off" }.to_string(),
        toml::Value::String(s) if !s.is_empty() && !s.contains([' ', '\t', '\n', '=']) => s.clone(),
        toml::Value::Array(items) => {
            let parts: Option<Vec<String>> = items
                .iter()
                .map(|it| match it {
                    toml::Value::Array(pair) if pair.len() == 2 => {
                        Some(format!("{}:{}", word(&pair[0])?, word(&pair[1])?))
                    }
                    toml::Value::Array(_) => None,
                    other => word(other),
                })
                .collect();
            parts.filter(|p| !p.is_empty())?.join(",")
        }
        _ => return None,
    })
}

impl Cx<'_> {
    /// The `[rig]` table as `--rig` words, checked for a system of `n_active` active joints
    /// on top of the URDF's `travel` item (if any).
    pub(super) fn rig(
        &self,
        table: Table<toml::Value>,
        n_active: usize,
        travel: Option<&str>,
    ) -> Result<RigDesc> {
        let header = self.header(span(table.span()));
        let mut words = String::new();
        let mut items: Vec<(usize, Span)> = Vec::new();
        for (key, value) in Self::in_order(table) {
            let at = span(value.span());
            let Some(w) = word(value.get_ref()) else {
                return Err(self.err(
                    ErrorKind::InvalidValue,
                    at,
                    format!("`{}` has a value the rig cannot take", key.get_ref()),
                    "give a number, a word in quotes (no spaces), true or false, or a list of them ([lower, upper] pairs for `travel`)",
                ));
            };
            if !words.is_empty() {
                words.push(' ');
            }
            let key_at = span(key.span());
            items.push((
                words.len() + 1,
                Span {
                    start: key_at.start,
                    end: at.end,
                },
            ));
            words.push_str(&format!("{}={w}", key.get_ref()));
        }
        let base = match travel {
            Some(t) => Rig::default()
                .parse_onto(t, n_active, "the URDF's <limit>")
                .map_err(|e| {
                    self.err(
                        ErrorKind::InvalidValue,
                        header,
                        e.to_string(),
                        "fix the joint's <limit lower upper> in the URDF",
                    )
                })?,
            None => Rig::default(),
        };
        base.parse_onto(&words, n_active, "[rig]").map_err(|e| {
            let at = items
                .iter()
                .rev()
                .find(|(col, _)| *col <= e.column)
                .map_or(header, |(_, s)| *s);
            self.err(
                ErrorKind::InvalidValue,
                at,
                e.why,
                "the keys and values of docs/guide/rig.md",
            )
        })?;
        Ok(RigDesc {
            words,
            span: header,
        })
    }
}
