//! The `[urdf]` table: a description whose coordinates, parameters and bodies come from a
//! URDF file (see [`crate::urdf`]).

use super::{span, Cx, Decl, RawFile, Result, TStr};
use crate::desc::{Description, ErrorKind, Inertia, Param, Potential, Spanned};
use crate::urdf::{Source, Tree, Where};
use serde::Deserialize;
use std::path::Path;

/// The `[urdf]` table as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawUrdf {
    file: Option<TStr>,
    passive: Option<TStr>,
    active: Option<toml::Spanned<Vec<TStr>>>,
    gravity: Option<super::Numbers>,
}

impl Cx<'_> {
    /// A description with a `[urdf]` table: the URDF gives the coordinates, the link
    /// parameters, the bodies and (with `gravity`) the potential.
    pub(super) fn urdf_description(
        &self,
        raw: RawFile,
        urdf: toml::Spanned<RawUrdf>,
    ) -> Result<Description> {
        let at = span(urdf.span());
        let replaced = [
            (raw.coordinates.as_ref().map(|t| t.span()), "[coordinates]"),
            (raw.mass_matrix.as_ref().map(|t| t.span()), "[mass_matrix]"),
            (
                raw.point_mass
                    .as_ref()
                    .and_then(|t| t.get_ref().first().map(|e| e.span())),
                "[[point_mass]]",
            ),
            (
                raw.body
                    .as_ref()
                    .and_then(|t| t.get_ref().first().map(|e| e.span())),
                "[[body]]",
            ),
        ];
        for (present, what) in replaced {
            if let Some(s) = present {
                return Err(self.err(
                    ErrorKind::InvalidValue,
                    self.header(span(s)),
                    format!("{what} cannot be given with [urdf]: the URDF gives the coordinates and the bodies"),
                    "remove it, or remove [urdf] and describe the system by hand",
                ));
            }
        }
        let system = self.require_table(
            raw.system,
            "[system]",
            "add a [system] table with `name`, `doc` and `source`",
        )?;
        let (name, doc, source) = self.system(system)?;
        let u = urdf.into_inner();
        let file = self.require(u.file, at, "file", "[urdf]")?;
        let passive = self.require(u.passive, at, "passive", "[urdf]")?;
        let active = self.require(u.active, at, "active", "[urdf]")?;
        let gravity = self.require(u.gravity, at, "gravity", "[urdf]")?;
        let gravity = self.numbers(
            &gravity,
            "gravity",
            3,
            "give gravity in the world frame as 3 numbers, as in [0.0, 0.0, -9.81]",
        )?;
        let file_span = self.content_span(&file);
        let dir = Path::new(self.path).parent().unwrap_or(Path::new(""));
        let path = dir.join(file.get_ref());
        let text = read_urdf(dir, &path)
            .map_err(|(kind, message, hint)| self.err(kind, file_span, message, hint))?;
        let names: Vec<&str> = active
            .get_ref()
            .iter()
            .map(|s| s.get_ref().as_str())
            .collect();
        let tree = Tree::parse(&text, passive.get_ref(), &names).map_err(|e| {
            let choice = match e.at {
                Where::Passive => Some(self.content_span(&passive)),
                Where::Active(i) => Some(
                    active
                        .get_ref()
                        .get(i)
                        .map_or(span(active.span()), |s| self.content_span(s)),
                ),
                Where::Urdf(_) => None,
            };
            e.locate(
                &path.display().to_string(),
                &text,
                choice.map(|s| (self.path, self.text, s)),
            )
        })?;
        let coords = tree.coord_names();
        let na = coords.len() - 1;
        let active: Vec<Spanned<String>> = (0..na)
            .map(|i| Spanned {
                value: coords[i].clone(),
                span: self.content_span(&active.get_ref()[i]),
            })
            .collect();
        let passive = Spanned {
            value: coords[na].clone(),
            span: self.content_span(&passive),
        };
        for name in active.iter().chain([&passive]) {
            self.check_name(name)?;
        }
        let at_file = |value| Spanned {
            value,
            span: file_span,
        };
        let mut params: Vec<Param> = tree
            .params()
            .into_iter()
            .map(|(name, value, unit)| Param {
                name: at_file(name),
                value: Spanned {
                    value,
                    span: file_span,
                },
                unit: at_file(unit.to_string()),
            })
            .collect();
        let from_file = params.len();
        let mut overridden = Vec::new();
        if let Some(p) = raw.parameters {
            for given in self.params(p)? {
                let Some(i) = params[..from_file]
                    .iter()
                    .position(|f| f.name.value == given.name.value)
                else {
                    params.push(given);
                    continue;
                };
                if params[i].unit.value != given.unit.value {
                    return Err(self.err(
                        ErrorKind::InvalidValue,
                        given.unit.span,
                        format!(
                            "`{}` overrides the URDF's parameter, which is in {}, not {}",
                            given.name.value, params[i].unit.value, given.unit.value
                        ),
                        format!(
                            "give the value in {} (units are not converted)",
                            params[i].unit.value
                        ),
                    ));
                }
                overridden.push((i, given.name.value.clone()));
                params[i] = given;
            }
        }
        overridden.sort();
        let overridden = overridden.into_iter().map(|(_, n)| n).collect();
        let lumped_raw = raw
            .lumped
            .map_or(Ok(Vec::new()), |l| self.lumped_names(l))?;
        let decls: Vec<Decl> = self.declare(&active, &passive, &params, &lumped_raw)?;
        let lumped = self.lumped(&lumped_raw, &decls)?;
        let potential = match raw.potential {
            None => Potential {
                f: None,
                gravity: None,
                span: self.header(at),
            },
            Some(p) => {
                let header = self.header(span(p.span()));
                let p = p.into_inner();
                if let Some(g) = p.gravity {
                    return Err(self.err(
                        ErrorKind::InvalidValue,
                        span(g.span()),
                        "with [urdf], gravity is given in the [urdf] table",
                        "remove `gravity` here; [potential] may add a spring potential `F = \"...\"`",
                    ));
                }
                Potential {
                    f: p.f
                        .map(|f| self.expr(&f, &decls, super::Allow::All))
                        .transpose()?,
                    gravity: None,
                    span: header,
                }
            }
        };
        let control = raw
            .control
            .map(|c| self.control(c, na, &decls))
            .transpose()?;
        let coords: Vec<&Spanned<String>> = active.iter().chain([&passive]).collect();
        let dissipation = self.dissipation(
            raw.dissipation,
            &coords,
            &decls,
            &tree.dissipation(),
            file_span,
        )?;
        let travel = dynamics_api::rig::Rig::travel_item(&tree.travel());
        let rig = self.rig_table(raw.rig, na, travel.as_deref(), control.is_some())?;
        Ok(Description {
            path: self.path.to_string(),
            text: self.text.to_string(),
            name,
            doc,
            source,
            active,
            passive,
            params,
            lumped,
            inertia: Inertia::Bodies {
                point_masses: Vec::new(),
                bodies: Vec::new(),
            },
            potential,
            control,
            drawing: None,
            overridden,
            dissipation,
            rig,
            travel,
            urdf: Some(Box::new(Source {
                path,
                text,
                tree,
                gravity: [gravity.value[0], gravity.value[1], gravity.value[2]],
                span: file_span,
            })),
        })
    }
}

/// Reads the URDF file `path` named by a description in `dir`. The rule for where it may be:
/// inside `dir` or a folder below it once links are resolved (a description is built by
/// `build.rs` and CI, so it may not make them read other files of the machine); a regular
/// file of at most [`crate::urdf::MAX_URDF_BYTES`].
fn read_urdf(
    dir: &Path,
    path: &Path,
) -> std::result::Result<String, (ErrorKind, String, &'static str)> {
    let at = |e: std::io::Error| {
        (
            ErrorKind::InvalidValue,
            format!("cannot read the URDF file {}: {e}", path.display()),
            "give the URDF file's path relative to this description's folder",
        )
    };
    let real = path.canonicalize().map_err(at)?;
    let base = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let base = base.canonicalize().map_err(at)?;
    if !real.starts_with(&base) {
        return Err((
            ErrorKind::InvalidValue,
            format!(
                "the URDF file {} is outside this description's folder {} (it resolves to {})",
                path.display(),
                base.display(),
                real.display()
            ),
            "copy the URDF file into the description's folder or a folder below it",
        ));
    }
    safe_io::read_string(&real, crate::urdf::MAX_URDF_BYTES).map_err(|e| match e {
        safe_io::Error::TooLarge { .. } => (
            ErrorKind::TooLarge,
            format!("cannot read the URDF file: {e}"),
            "a URDF of this size is past what the generator handles (see docs/reference/limits.md)",
        ),
        e => (
            ErrorKind::InvalidValue,
            format!("cannot read the URDF file: {e}"),
            "give the path of a regular URDF file in this description's folder",
        ),
    })
}
