//! The optional `[drawing]` table:
//!
//! ```toml
//! [drawing]
//! points = [
//!     { name = "O", at = ["0", "0", "0"] },
//!     { name = "A", at = ["la * cos(phi)", "la * sin(phi)", "0"] },
//! ]
//! segments = [["O", "A"]]
//! joints = { phi = "O" }          # optional: where each coordinate's joint sits
//! masses = ["A"]                  # optional: points drawn as masses
//! up = [0, 0, 1]                  # optional: default y (planar) or z (spatial)
//! ```

use super::{edit_distance, span, Allow, Cx, Decl, Result, TStr};
use crate::desc::{DrawPoint, DrawingDesc, ErrorKind, Spanned};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDrawing {
    points: Option<toml::Spanned<Vec<toml::Spanned<RawPoint>>>>,
    segments: Option<toml::Spanned<Vec<toml::Spanned<Vec<TStr>>>>>,
    joints: Option<toml::Spanned<BTreeMap<TStr, TStr>>>,
    masses: Option<toml::Spanned<Vec<TStr>>>,
    up: Option<toml::Spanned<Vec<toml::Spanned<f64>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPoint {
    name: Option<TStr>,
    at: Option<toml::Spanned<Vec<TStr>>>,
}

impl Cx<'_> {
    /// The `[drawing]` table: point names unique, positions of one dimension (2 or 3),
    /// segments and joints naming declared points and coordinates.
    pub(super) fn drawing(
        &self,
        raw: toml::Spanned<RawDrawing>,
        active: &[Spanned<String>],
        passive: &Spanned<String>,
        names: &[Decl],
    ) -> Result<DrawingDesc> {
        let at = span(raw.span());
        let header = self.header(at);
        let d = raw.into_inner();
        let raw_points = self.require(d.points, at, "points", "[drawing]")?;
        if raw_points.get_ref().is_empty() {
            return Err(self.err(
                ErrorKind::MissingBlock,
                span(raw_points.span()),
                "`points` is empty",
                "give at least one point: `{ name = \"O\", at = [\"0\", \"0\"] }`",
            ));
        }
        let mut points: Vec<DrawPoint> = Vec::new();
        let mut dim = None;
        for p in raw_points.into_inner() {
            let pat = span(p.span());
            let p = p.into_inner();
            let name = self.require(p.name, pat, "name", "a point of [drawing]")?;
            let pos = self.require(p.at, pat, "at", "a point of [drawing]")?;
            let name = self.spanned(&name);
            self.check_name(&name)?;
            if let Some(first) = points.iter().find(|q| q.name.value == name.value) {
                return Err(self.err(
                    ErrorKind::DuplicateName,
                    name.span,
                    format!(
                        "the point `{}` is named twice in [drawing] (first on line {})",
                        name.value,
                        self.line_of(first.name.span)
                    ),
                    "give every point its own name",
                ));
            }
            let len = pos.get_ref().len();
            if len != 2 && len != 3 || dim.is_some_and(|d| d != len) {
                let message = match dim {
                    Some(d) if len == 2 || len == 3 => {
                        format!("`at` has {len} entries, but the first point has {d}")
                    }
                    _ => format!("`at` has {len} entries, expected 2 (planar) or 3 (spatial)"),
                };
                return Err(self.err(
                    ErrorKind::WrongSize,
                    span(pos.span()),
                    message,
                    "give every point 2 coordinates (planar) or every point 3 (spatial)",
                ));
            }
            dim = Some(len);
            let at = self.exprs(pos.get_ref(), names, Allow::All)?;
            points.push(DrawPoint { name, at });
        }
        let find = |s: &TStr| -> Result<usize> {
            let want = s.get_ref();
            if let Some(i) = points.iter().position(|p| &p.name.value == want) {
                return Ok(i);
            }
            let list: Vec<&str> = points.iter().map(|p| p.name.value.as_str()).collect();
            let near = list
                .iter()
                .map(|n| (edit_distance(want, n), *n))
                .min()
                .filter(|(d, _)| *d <= 2)
                .map_or(
                    "name a point listed under `points`".to_string(),
                    |(_, n)| format!("did you mean `{n}`?"),
                );
            Err(self.err(
                ErrorKind::UnknownIdentifier,
                self.content_span(s),
                format!(
                    "`{want}` is not a point of [drawing]; the points are {}",
                    list.join(", ")
                ),
                near,
            ))
        };
        let mut segments = Vec::new();
        if let Some(segs) = d.segments {
            for seg in segs.get_ref() {
                let ends = seg.get_ref();
                if ends.len() != 2 {
                    return Err(self.err(
                        ErrorKind::WrongSize,
                        span(seg.span()),
                        format!("a segment has {} entries, expected 2", ends.len()),
                        "write a segment as `[\"A\", \"B\"]`: the names of its two end points",
                    ));
                }
                segments.push([find(&ends[0])?, find(&ends[1])?]);
            }
        }
        let coords: Vec<&Spanned<String>> = active.iter().chain([passive]).collect();
        let mut joints = Vec::new();
        if let Some(js) = d.joints {
            let mut entries: Vec<_> = js.into_inner().into_iter().collect();
            entries.sort_by_key(|(k, _)| k.span().start);
            for (coord, point) in entries {
                let Some(c) = coords.iter().position(|c| &c.value == coord.get_ref()) else {
                    let list: Vec<&str> = coords.iter().map(|c| c.value.as_str()).collect();
                    return Err(self.err(
                        ErrorKind::UnknownIdentifier,
                        self.content_span(&coord),
                        format!(
                            "`{}` is not a coordinate; the coordinates are {}",
                            coord.get_ref(),
                            list.join(", ")
                        ),
                        "key each joint by the coordinate that turns it",
                    ));
                };
                joints.push((c, find(&point)?));
            }
        }
        let masses = match d.masses {
            Some(ms) => ms.get_ref().iter().map(find).collect::<Result<_>>()?,
            None => Vec::new(),
        };
        let up = match d.up {
            None => None,
            Some(v) => {
                let at = span(v.span());
                let xs = v.get_ref();
                if xs.len() != dim.unwrap_or(2) {
                    return Err(self.err(
                        ErrorKind::WrongSize,
                        at,
                        format!(
                            "`up` has {} entries, but the points have {}",
                            xs.len(),
                            dim.unwrap_or(2)
                        ),
                        "give the upward direction with as many entries as a point",
                    ));
                }
                let mut u = [0.0; 3];
                for (k, x) in xs.iter().enumerate() {
                    u[k] = self.finite(x)?.value;
                }
                if u.iter().all(|x| *x == 0.0) {
                    return Err(self.err(
                        ErrorKind::InvalidValue,
                        at,
                        "`up` is the zero vector",
                        "give a nonzero direction, for example `[0, 0, 1]`",
                    ));
                }
                Some(u)
            }
        };
        Ok(DrawingDesc {
            points,
            segments,
            joints,
            masses,
            up,
            span: header,
        })
    }
}
