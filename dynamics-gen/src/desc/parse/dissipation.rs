//! The optional `[dissipation]` table: viscous damping and Coulomb friction per coordinate,
//! each an expression of the parameters.
//!
//! ```toml
//! [dissipation]
//! elbow = { damping = "d2", friction = "0.01" }   # N m s/rad and N m (N s/m and N)
//! shoulder = { damping = "0.05" }
//! ```
//!
//! With `[urdf]`, the joints' `<dynamics damping friction>` come first; a key given here
//! replaces the file's value of its coordinate (the other key keeps the file's).

use super::{span, Allow, Cx, Decl, Result, TStr, Table};
use crate::desc::{Ast, Dissipation, ErrorKind, Spanned};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDissipation {
    damping: Option<TStr>,
    friction: Option<TStr>,
}

/// A number of a URDF file as an expression located at `at`.
fn literal(value: f64, at: crate::desc::Span) -> Option<Ast> {
    (value != 0.0).then(|| Ast::Num {
        text: format!("{value:?}"),
        span: at,
    })
}

impl Cx<'_> {
    /// The dissipation per coordinate: `from_file[i]` (damping, friction) for coordinate `i`
    /// of `[q1.., q2]` (a URDF's, located at `file_span`), replaced by the table's entries.
    pub(super) fn dissipation(
        &self,
        table: Option<Table<RawDissipation>>,
        coords: &[&Spanned<String>],
        names: &[Decl],
        from_file: &[(f64, f64)],
        file_span: crate::desc::Span,
    ) -> Result<Vec<Dissipation>> {
        let mut out: Vec<Dissipation> = from_file
            .iter()
            .enumerate()
            .filter(|(_, (d, f))| *d != 0.0 || *f != 0.0)
            .map(|(coord, &(d, f))| Dissipation {
                coord,
                damping: literal(d, file_span),
                friction: literal(f, file_span),
                span: file_span,
            })
            .collect();
        let Some(table) = table else {
            return Ok(out);
        };
        for (key, raw) in Self::in_order(table) {
            let at = span(raw.span());
            let Some(coord) = coords.iter().position(|c| c.value == *key.get_ref()) else {
                let known: Vec<&str> = coords.iter().map(|c| c.value.as_str()).collect();
                return Err(self.err(
                    ErrorKind::UnknownIdentifier,
                    self.content_span(&key),
                    format!("`{}` is not a coordinate", key.get_ref()),
                    format!(
                        "[dissipation] takes one entry per coordinate: {}",
                        known.join(", ")
                    ),
                ));
            };
            let r = raw.into_inner();
            if r.damping.is_none() && r.friction.is_none() {
                return Err(self.err(
                    ErrorKind::MissingBlock,
                    at,
                    format!("the entry of `{}` gives neither `damping` nor `friction`", key.get_ref()),
                    "give `damping = \"...\"` (viscous) and/or `friction = \"...\"` (Coulomb), or remove it",
                ));
            }
            let what = "[dissipation]";
            let expr = |e: Option<TStr>| {
                e.map(|e| self.expr(&e, names, Allow::Constants(what)))
                    .transpose()
            };
            let (damping, friction) = (expr(r.damping)?, expr(r.friction)?);
            let file = out
                .iter()
                .position(|d| d.coord == coord)
                .map(|i| out.remove(i));
            let (file_d, file_f) = file.map_or((None, None), |d| (d.damping, d.friction));
            out.push(Dissipation {
                coord,
                damping: damping.or(file_d),
                friction: friction.or(file_f),
                span: at,
            });
        }
        out.sort_by_key(|d| d.coord);
        Ok(out)
    }
}
