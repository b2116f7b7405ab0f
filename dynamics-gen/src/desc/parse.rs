//! The TOML schema of a description, and the checks on names, sizes and values.

use super::syntax::{parse_expr_placed, Placement};
use super::{
    Ast, Axis, Body, BodyFrame, DescError, Description, ErrorKind, Func, Inertia, Lumped, Param,
    PointMass, Potential, Span, Spanned,
};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;

mod bodies;
mod control;
mod dissipation;
mod drawing;
mod rig;

type TStr = toml::Spanned<String>;
type Table<V> = toml::Spanned<BTreeMap<TStr, toml::Spanned<V>>>;
type Numbers = toml::Spanned<Vec<toml::Spanned<f64>>>;
use bodies::{RawBody, RawPointMass};
type RawPointMasses = toml::Spanned<Vec<toml::Spanned<RawPointMass>>>;
type RawBodies = toml::Spanned<Vec<toml::Spanned<RawBody>>>;
type Result<T> = std::result::Result<T, DescError>;

mod urdf;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    system: Option<toml::Spanned<RawSystem>>,
    coordinates: Option<toml::Spanned<RawCoordinates>>,
    parameters: Option<Table<RawParam>>,
    lumped: Option<Table<String>>,
    mass_matrix: Option<toml::Spanned<RawMassMatrix>>,
    point_mass: Option<RawPointMasses>,
    body: Option<RawBodies>,
    potential: Option<toml::Spanned<RawPotential>>,
    control: Option<toml::Spanned<control::RawControl>>,
    urdf: Option<toml::Spanned<urdf::RawUrdf>>,
    drawing: Option<toml::Spanned<drawing::RawDrawing>>,
    dissipation: Option<Table<dissipation::RawDissipation>>,
    rig: Option<Table<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSystem {
    name: Option<TStr>,
    doc: Option<TStr>,
    source: Option<TStr>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCoordinates {
    active: Option<toml::Spanned<Vec<TStr>>>,
    passive: Option<TStr>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    value: Option<toml::Spanned<f64>>,
    unit: Option<TStr>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMassMatrix {
    #[serde(rename = "M11")]
    m11: Option<toml::Spanned<Vec<toml::Spanned<Vec<TStr>>>>>,
    #[serde(rename = "M12")]
    m12: Option<toml::Spanned<Vec<TStr>>>,
    #[serde(rename = "M22")]
    m22: Option<TStr>,
}

enum RawInertia {
    Blocks(toml::Spanned<RawMassMatrix>),
    Bodies(Option<RawPointMasses>, Option<RawBodies>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPotential {
    #[serde(rename = "F")]
    f: Option<TStr>,
    gravity: Option<toml::Spanned<Vec<TStr>>>,
}

/// Parses and checks the description `text`, read from `path`.
pub fn parse(path: &str, text: &str) -> Result<Description> {
    let cx = Cx { path, text };
    cx.toml_syntax()?;
    let raw: RawFile =
        toml::from_str(text).map_err(|e| cx.toml_error(ErrorKind::InvalidValue, &e))?;
    cx.description(raw)
}

/// Levenshtein distance between two names, in characters.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// What a declared name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Coordinate,
    Param,
    /// The lumped parameter at this index of `[lumped]`.
    Lumped(usize),
}

impl Kind {
    fn noun(self) -> &'static str {
        match self {
            Kind::Coordinate => "a coordinate",
            Kind::Param => "a parameter",
            Kind::Lumped(_) => "a lumped parameter",
        }
    }
}

struct Decl {
    name: String,
    kind: Kind,
    span: Span,
}

/// Which names an expression may use.
#[derive(Clone, Copy)]
enum Allow<'a> {
    /// Coordinates, parameters and lumped parameters.
    All,
    /// Parameters and lumped parameters; `what` names the place, for the message.
    Constants(&'a str),
    /// Parameters and the lumped parameters before this index (the one being defined).
    LumpedBefore(usize, &'a str),
}

/// The parsing context: the file, for locating errors.
struct Cx<'a> {
    path: &'a str,
    text: &'a str,
}

fn span(r: Range<usize>) -> Span {
    Span {
        start: r.start,
        end: r.end,
    }
}

/// `n` with the singular or plural noun.
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

const NO_SPAN: Span = Span { start: 0, end: 0 };

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn is_upper_camel(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_uppercase())
        && chars.all(|c| c.is_ascii_alphanumeric())
        && s != "Self"
}

const RUST_KEYWORDS: [&str; 38] = [
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use",
    "where", "while", "gen",
];

impl<'a> Cx<'a> {
    fn err(
        &self,
        kind: ErrorKind,
        at: Span,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> DescError {
        DescError::new(kind, self.path, self.text, at, message, hint)
    }

    fn toml_syntax(&self) -> Result<()> {
        self.text
            .parse::<toml::Table>()
            .map(drop)
            .map_err(|e| self.toml_error(ErrorKind::Syntax, &e))
    }

    fn toml_error(&self, kind: ErrorKind, e: &toml::de::Error) -> DescError {
        let at = e.span().map_or(NO_SPAN, span);
        let message = e.message().trim().replace('\n', "; ");
        let hint = if kind == ErrorKind::Syntax {
            "fix the TOML syntax here: strings in quotes, one `key = value` per line"
        } else if message.starts_with("unknown field") {
            "remove or rename the key; the allowed keys are listed in the message"
        } else {
            "give a value of the type the schema expects here"
        };
        self.err(kind, at, message, hint)
    }

    fn line_of(&self, at: Span) -> usize {
        self.text[..at.start.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    /// The `[table]` header of a table's span, or the span itself for an inline table.
    fn header(&self, at: Span) -> Span {
        let rest = &self.text[at.start.min(self.text.len())..];
        if !rest.starts_with('[') {
            return at;
        }
        let close = if rest.starts_with("[[") { "]]" } else { "]" };
        let line = rest.lines().next().unwrap_or("");
        let len = line.find(close).map_or(line.len(), |i| i + close.len());
        Span {
            start: at.start,
            end: at.start + len,
        }
    }

    /// Where the content of a string value sits: verbatim at an offset, or escaped.
    fn placement(&self, s: &TStr) -> Placement {
        let whole = span(s.span());
        let raw = &self.text[s.span()];
        let (delim, skip_newline) = if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            (3, true)
        } else if raw.starts_with('"') || raw.starts_with('\'') {
            (1, false)
        } else {
            return Placement::At(whole.start);
        };
        if raw.len() < 2 * delim {
            return Placement::Within(whole);
        }
        let mut start = whole.start + delim;
        let mut inner = &raw[delim..raw.len() - delim];
        if skip_newline {
            let trimmed = inner
                .strip_prefix("\r\n")
                .or_else(|| inner.strip_prefix('\n'))
                .unwrap_or(inner);
            start += inner.len() - trimmed.len();
            inner = trimmed;
        }
        if inner == s.get_ref() {
            Placement::At(start)
        } else {
            Placement::Within(whole)
        }
    }

    /// The span of a string's content when it is verbatim, else of the whole string.
    fn content_span(&self, s: &TStr) -> Span {
        match self.placement(s) {
            Placement::At(start) => Span {
                start,
                end: start + s.get_ref().len(),
            },
            Placement::Within(whole) => whole,
        }
    }

    fn spanned(&self, s: &TStr) -> Spanned<String> {
        Spanned {
            value: s.get_ref().clone(),
            span: self.content_span(s),
        }
    }

    fn require<T>(&self, value: Option<T>, table: Span, key: &str, table_name: &str) -> Result<T> {
        value.ok_or_else(|| {
            self.err(
                ErrorKind::MissingBlock,
                self.header(table),
                format!("missing key `{key}` in {table_name}"),
                format!("add `{key} = ...` to {table_name}"),
            )
        })
    }

    fn require_table<T>(&self, value: Option<T>, name: &str, hint: &str) -> Result<T> {
        value.ok_or_else(|| {
            self.err(
                ErrorKind::MissingBlock,
                NO_SPAN,
                format!("missing table {name}"),
                hint,
            )
        })
    }

    fn description(&self, mut raw: RawFile) -> Result<Description> {
        if let Some(u) = raw.urdf.take() {
            return self.urdf_description(raw, u);
        }
        let system = self.require_table(
            raw.system,
            "[system]",
            "add a [system] table with `name`, `doc` and `source`",
        )?;
        let coordinates = self.require_table(
            raw.coordinates,
            "[coordinates]",
            "add a [coordinates] table with `active = [...]` and `passive = \"...\"`",
        )?;
        let inertia = self.inertia_source(raw.mass_matrix, raw.point_mass, raw.body)?;
        let potential = self.require_table(
            raw.potential,
            "[potential]",
            "add a [potential] table with the potential energy `F = \"...\"`",
        )?;
        let (name, doc, source) = self.system(system)?;
        let (active, passive) = self.coordinates(coordinates)?;
        let params = raw.parameters.map_or(Ok(Vec::new()), |p| self.params(p))?;
        let lumped_raw = raw
            .lumped
            .map_or(Ok(Vec::new()), |l| self.lumped_names(l))?;
        let names = self.declare(&active, &passive, &params, &lumped_raw)?;
        let lumped = self.lumped(&lumped_raw, &names)?;
        let inertia = match inertia {
            RawInertia::Blocks(m) => self.blocks(m, active.len(), &names)?,
            RawInertia::Bodies(p, b) => self.bodies(p, b, &names)?,
        };
        let potential = self.potential(potential, &inertia, &names)?;
        let control = raw
            .control
            .map(|c| self.control(c, active.len(), &names))
            .transpose()?;
        let drawing = raw
            .drawing
            .map(|d| self.drawing(d, &active, &passive, &names))
            .transpose()?;
        let coords: Vec<&Spanned<String>> = active.iter().chain([&passive]).collect();
        let dissipation =
            self.dissipation(raw.dissipation, &coords, &names, &[], Span::default())?;
        let rig = self.rig_table(raw.rig, active.len(), None, control.is_some())?;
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
            inertia,
            potential,
            control,
            urdf: None,
            drawing,
            overridden: Vec::new(),
            dissipation,
            rig,
            travel: None,
        })
    }

    /// Exactly one of the two ways to give the inertia: blocks, or point masses and bodies.
    fn inertia_source(
        &self,
        blocks: Option<toml::Spanned<RawMassMatrix>>,
        masses: Option<RawPointMasses>,
        bodies: Option<RawBodies>,
    ) -> Result<RawInertia> {
        let masses = masses.filter(|m| !m.get_ref().is_empty());
        let bodies = bodies.filter(|b| !b.get_ref().is_empty());
        let first_entry = masses
            .as_ref()
            .map(|m| (m.get_ref()[0].span(), "[[point_mass]]"))
            .into_iter()
            .chain(bodies.as_ref().map(|b| (b.get_ref()[0].span(), "[[body]]")))
            .min_by_key(|(r, _)| r.start);
        match (blocks, first_entry) {
            (None, None) => Err(self.err(
                ErrorKind::MissingBlock,
                NO_SPAN,
                "missing inertia: neither [mass_matrix] nor [[point_mass]] nor [[body]] is given",
                "add a [mass_matrix] table (M11, M12, M22), or [[point_mass]] and [[body]] entries",
            )),
            (Some(b), Some((first, what))) => {
                let later = span(std::cmp::max_by_key(b.span(), first, |r| r.start));
                Err(self.err(
                    ErrorKind::MissingBlock,
                    self.header(later),
                    format!("both [mass_matrix] and {what} are given"),
                    "describe the inertia one way only: blocks, or point masses and bodies",
                ))
            }
            (Some(b), None) => Ok(RawInertia::Blocks(b)),
            (None, Some(_)) => Ok(RawInertia::Bodies(masses, bodies)),
        }
    }

    fn system(
        &self,
        raw: toml::Spanned<RawSystem>,
    ) -> Result<(Spanned<String>, Spanned<String>, Spanned<String>)> {
        let at = span(raw.span());
        let sys = raw.into_inner();
        let name = self.require(sys.name, at, "name", "[system]")?;
        let doc = self.require(sys.doc, at, "doc", "[system]")?;
        let source = self.require(sys.source, at, "source", "[system]")?;
        let name = self.spanned(&name);
        if !is_upper_camel(&name.value) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                name.span,
                format!(
                    "`{}` is not a valid Rust type name in UpperCamelCase",
                    name.value
                ),
                "use ASCII letters and digits starting with a capital, as in `RotaryPendulum`",
            ));
        }
        // Names the generated module imports or defines besides the system itself.
        const TAKEN: &[&str] = &[
            "Defaults",
            "Linearization",
            "Matrix",
            "ParamInfo",
            "System",
            "SystemInfo",
            "Terms",
            "Vector",
            "SMatrix",
            "SVector",
            "Self",
            "Option",
            "Some",
            "None",
            "Default",
        ];
        if TAKEN.contains(&name.value.as_str()) || name.value.ends_with("Params") {
            return Err(self.err(
                ErrorKind::InvalidValue,
                name.span,
                format!("`{}` would clash with a name the generated code uses", name.value),
                "pick another type name (it may not be one of the trait's types or end in `Params`)",
            ));
        }
        Ok((name, self.spanned(&doc), self.spanned(&source)))
    }

    fn coordinates(
        &self,
        raw: toml::Spanned<RawCoordinates>,
    ) -> Result<(Vec<Spanned<String>>, Spanned<String>)> {
        let at = span(raw.span());
        let coords = raw.into_inner();
        let active = self.require(coords.active, at, "active", "[coordinates]")?;
        let passive = self.require(coords.passive, at, "passive", "[coordinates]")?;
        if active.get_ref().is_empty() {
            return Err(self.err(
                ErrorKind::MissingBlock,
                span(active.span()),
                "no active coordinates",
                "list at least one actuated coordinate, as in `active = [\"phi\"]`",
            ));
        }
        let active: Vec<_> = active.get_ref().iter().map(|s| self.spanned(s)).collect();
        let passive = self.spanned(&passive);
        for name in active.iter().chain([&passive]) {
            self.check_name(name)?;
        }
        Ok((active, passive))
    }

    fn check_name(&self, name: &Spanned<String>) -> Result<()> {
        if !is_identifier(&name.value) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                name.span,
                format!("`{}` is not a valid name", name.value),
                "names are ASCII letters, digits and `_`, not starting with a digit",
            ));
        }
        if RUST_KEYWORDS.contains(&name.value.as_str()) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                name.span,
                format!("`{}` is a Rust keyword and cannot be a name", name.value),
                "rename it, for example with a suffix",
            ));
        }
        Ok(())
    }

    /// Entries of a table in the order they appear in the file.
    /// The `[rig]` table, which needs a `[control]` table (a rig runs the controller).
    fn rig_table(
        &self,
        table: Option<Table<toml::Value>>,
        n_active: usize,
        travel: Option<&str>,
        has_control: bool,
    ) -> Result<Option<crate::desc::RigDesc>> {
        let Some(table) = table else {
            return Ok(None);
        };
        if !has_control {
            return Err(self.err(
                ErrorKind::MissingBlock,
                self.header(span(table.span())),
                "a [rig] table without a [control] table",
                "a rig runs the controller: add a [control] table with the upright",
            ));
        }
        self.rig(table, n_active, travel).map(Some)
    }

    fn in_order<V>(table: Table<V>) -> Vec<(TStr, toml::Spanned<V>)> {
        let mut entries: Vec<_> = table.into_inner().into_iter().collect();
        entries.sort_by_key(|(k, _)| k.span().start);
        entries
    }

    fn params(&self, table: Table<RawParam>) -> Result<Vec<Param>> {
        Self::in_order(table)
            .into_iter()
            .map(|(key, value)| self.param(key, value))
            .collect()
    }

    fn param(&self, key: TStr, raw: toml::Spanned<RawParam>) -> Result<Param> {
        let name = self.spanned(&key);
        self.check_name(&name)?;
        let at = span(raw.span());
        let table_name = format!("parameter `{}`", name.value);
        let p = raw.into_inner();
        let value = self.require(p.value, at, "value", &table_name)?;
        let unit = self.require(p.unit, at, "unit", &table_name)?;
        let value = self.finite(&value)?;
        Ok(Param {
            name,
            value,
            unit: self.spanned(&unit),
        })
    }

    fn finite(&self, v: &toml::Spanned<f64>) -> Result<Spanned<f64>> {
        let at = span(v.span());
        if !v.get_ref().is_finite() {
            return Err(self.err(
                ErrorKind::InvalidValue,
                at,
                format!("the value `{}` is not a finite number", v.get_ref()),
                "give a finite number such as `0.5`",
            ));
        }
        Ok(Spanned {
            value: *v.get_ref(),
            span: at,
        })
    }

    fn lumped_names(&self, table: Table<String>) -> Result<Vec<(Spanned<String>, TStr)>> {
        Self::in_order(table)
            .into_iter()
            .map(|(key, value)| {
                let name = self.spanned(&key);
                self.check_name(&name)?;
                Ok((name, value))
            })
            .collect()
    }

    /// Collects all declared names, rejecting duplicates and reserved words.
    fn declare(
        &self,
        active: &[Spanned<String>],
        passive: &Spanned<String>,
        params: &[Param],
        lumped: &[(Spanned<String>, TStr)],
    ) -> Result<Vec<Decl>> {
        let decl = |name: &Spanned<String>, kind| Decl {
            name: name.value.clone(),
            kind,
            span: name.span,
        };
        let mut decls: Vec<Decl> = active
            .iter()
            .chain([passive])
            .map(|c| decl(c, Kind::Coordinate))
            .chain(params.iter().map(|p| decl(&p.name, Kind::Param)))
            .chain(
                lumped
                    .iter()
                    .enumerate()
                    .map(|(i, (n, _))| decl(n, Kind::Lumped(i))),
            )
            .collect();
        decls.sort_by_key(|d| d.span.start);
        for (i, d) in decls.iter().enumerate() {
            self.check_reserved(d)?;
            if let Some(first) = decls[..i].iter().find(|e| e.name == d.name) {
                return Err(self.err(
                    ErrorKind::DuplicateName,
                    d.span,
                    format!(
                        "`{}` is declared twice: as {} on line {} and as {} here",
                        d.name,
                        first.kind.noun(),
                        self.line_of(first.span),
                        d.kind.noun()
                    ),
                    "coordinates, parameters and lumped parameters share one namespace: rename one",
                ));
            }
        }
        Ok(decls)
    }

    fn check_reserved(&self, d: &Decl) -> Result<()> {
        let what = if d.name == "pi" {
            "the constant pi"
        } else if Func::from_name(&d.name).is_some() {
            "a function"
        } else {
            return Ok(());
        };
        Err(self.err(
            ErrorKind::DuplicateName,
            d.span,
            format!("`{}` is reserved: it names {what}", d.name),
            "choose another name",
        ))
    }

    fn lumped(&self, raw: &[(Spanned<String>, TStr)], names: &[Decl]) -> Result<Vec<Lumped>> {
        raw.iter()
            .enumerate()
            .map(|(i, (name, src))| {
                let what = format!("the lumped parameter `{}`", name.value);
                let expr = self.expr(src, names, Allow::LumpedBefore(i, &what))?;
                Ok(Lumped {
                    name: name.clone(),
                    expr,
                })
            })
            .collect()
    }

    /// Parses an expression string and checks its names.
    fn expr(&self, src: &TStr, names: &[Decl], allow: Allow) -> Result<Ast> {
        if src.get_ref().trim().is_empty() {
            return Err(self.err(
                ErrorKind::Syntax,
                span(src.span()),
                "empty expression",
                "write an expression, for example `0` or `m * g * l`",
            ));
        }
        let ast = parse_expr_placed(self.path, self.text, self.placement(src), src.get_ref())?;
        self.check_idents(&ast, names, allow)?;
        Ok(ast)
    }

    fn check_idents(&self, ast: &Ast, names: &[Decl], allow: Allow) -> Result<()> {
        match ast {
            Ast::Num { .. } => Ok(()),
            Ast::Ident { name, span } => self.check_ident(name, *span, names, allow),
            Ast::Neg { arg, .. } | Ast::Call { arg, .. } => self.check_idents(arg, names, allow),
            Ast::Binary { lhs, rhs, .. } => {
                self.check_idents(lhs, names, allow)?;
                self.check_idents(rhs, names, allow)
            }
        }
    }

    fn check_ident(&self, name: &str, at: Span, names: &[Decl], allow: Allow) -> Result<()> {
        if name == "pi" {
            return Ok(());
        }
        let Some(decl) = names.iter().find(|d| d.name == name) else {
            return Err(self.unknown_ident(name, at, names));
        };
        let wrong = |message: String, hint: &str| {
            Err(self.err(ErrorKind::WrongKindOfName, at, message, hint))
        };
        match (allow, decl.kind) {
            (Allow::All, _) | (_, Kind::Param) => Ok(()),
            (Allow::Constants(what) | Allow::LumpedBefore(_, what), Kind::Coordinate) => wrong(
                format!("`{name}` is a coordinate, but {what} may depend on parameters only"),
                "use coordinates in the mass matrix, point positions and the potential only",
            ),
            (Allow::Constants(_), Kind::Lumped(_)) => Ok(()),
            (Allow::LumpedBefore(i, what), Kind::Lumped(j)) if j >= i => wrong(
                if i == j {
                    format!("{what} refers to itself")
                } else {
                    format!("`{name}` is defined after {what}, which may use only earlier lumped parameters")
                },
                "a lumped parameter may use physical parameters and the lumped parameters above it",
            ),
            (Allow::LumpedBefore(..), Kind::Lumped(_)) => Ok(()),
        }
    }

    fn unknown_ident(&self, name: &str, at: Span, names: &[Decl]) -> DescError {
        let list = |kind: fn(Kind) -> bool| {
            let v: Vec<&str> = names
                .iter()
                .filter(|d| kind(d.kind))
                .map(|d| d.name.as_str())
                .collect();
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        let message = format!(
            "unknown identifier `{name}`; the names declared are: coordinates {}; parameters {}; lumped parameters {}; and the constant pi",
            list(|k| k == Kind::Coordinate),
            list(|k| k == Kind::Param),
            list(|k| matches!(k, Kind::Lumped(_))),
        );
        let nearest = names
            .iter()
            .map(|d| d.name.as_str())
            .chain(["pi"])
            .map(|n| (edit_distance(name, n), n))
            .min();
        let hint = match nearest {
            Some((d, n)) if d <= 2 && d < name.chars().count() => format!("did you mean `{n}`?"),
            _ => format!("declare `{name}` under [parameters] or [lumped], or fix the spelling"),
        };
        self.err(ErrorKind::UnknownIdentifier, at, message, hint)
    }

    fn exprs(&self, srcs: &[TStr], names: &[Decl], allow: Allow) -> Result<Vec<Ast>> {
        srcs.iter().map(|s| self.expr(s, names, allow)).collect()
    }

    fn blocks(
        &self,
        raw: toml::Spanned<RawMassMatrix>,
        n: usize,
        names: &[Decl],
    ) -> Result<Inertia> {
        let at = span(raw.span());
        let mm = raw.into_inner();
        let m11 = self.require(mm.m11, at, "M11", "[mass_matrix]")?;
        let m12 = self.require(mm.m12, at, "M12", "[mass_matrix]")?;
        let m22 = self.require(mm.m22, at, "M22", "[mass_matrix]")?;
        let m11_full = self.check_m11(&m11, n)?;
        if m12.get_ref().len() != n {
            return Err(self.wrong_size(&m12, "M12", n, "one entry per active coordinate"));
        }
        let m11 = m11
            .get_ref()
            .iter()
            .map(|row| self.exprs(row.get_ref(), names, Allow::All))
            .collect::<Result<_>>()?;
        Ok(Inertia::Blocks {
            m11,
            m11_full,
            m12: self.exprs(m12.get_ref(), names, Allow::All)?,
            m22: self.expr(&m22, names, Allow::All)?,
            span: self.header(at),
        })
    }

    fn wrong_size<T>(
        &self,
        v: &toml::Spanned<Vec<T>>,
        what: &str,
        n: usize,
        hint: &str,
    ) -> DescError {
        self.err(
            ErrorKind::WrongSize,
            span(v.span()),
            format!(
                "`{what}` has {}, expected {n}",
                count(v.get_ref().len(), "entry", "entries")
            ),
            hint,
        )
    }

    /// Checks the shape of `M11`; returns whether it is given in full (else upper triangle).
    fn check_m11(
        &self,
        m11: &toml::Spanned<Vec<toml::Spanned<Vec<TStr>>>>,
        n: usize,
    ) -> Result<bool> {
        let rows = m11.get_ref();
        if rows.len() != n {
            return Err(self.err(
                ErrorKind::WrongSize,
                span(m11.span()),
                format!(
                    "`M11` has {}, but there are {n} active coordinates",
                    count(rows.len(), "row", "rows")
                ),
                "give one row per active coordinate",
            ));
        }
        let full = n > 1 && rows[1].get_ref().len() == n;
        let form = if full {
            "the full matrix"
        } else {
            "the upper triangle"
        };
        for (i, row) in rows.iter().enumerate() {
            let expected = if full { n } else { n - i };
            if row.get_ref().len() != expected {
                return Err(self.err(
                    ErrorKind::WrongSize,
                    span(row.span()),
                    format!(
                        "row {} of `M11` has {}, expected {expected} for {form}",
                        i + 1,
                        count(row.get_ref().len(), "entry", "entries")
                    ),
                    "give the upper triangle (row i has n - i + 1 entries) or every row in full (n entries)",
                ));
            }
        }
        Ok(full)
    }

    fn potential(
        &self,
        raw: toml::Spanned<RawPotential>,
        inertia: &Inertia,
        names: &[Decl],
    ) -> Result<Potential> {
        let header = self.header(span(raw.span()));
        let p = raw.into_inner();
        if p.f.is_none() && p.gravity.is_none() {
            return Err(self.err(
                ErrorKind::MissingBlock,
                header,
                "missing key `F` in [potential] (or `gravity`)",
                "add `F = \"...\"`, or `gravity = [\"0\", \"-g\"]` to derive F from the masses",
            ));
        }
        let f = p.f.map(|f| self.expr(&f, names, Allow::All)).transpose()?;
        let gravity = match p.gravity {
            None => None,
            Some(g) => {
                let dim = match inertia {
                    Inertia::Bodies {
                        point_masses,
                        bodies,
                    } => point_masses
                        .first()
                        .map(|m| m.position.len())
                        .or(bodies.first().map(|b| b.com.len())),
                    Inertia::Blocks { .. } => None,
                };
                let Some(dim) = dim else {
                    return Err(self.err(
                        ErrorKind::InvalidValue,
                        span(g.span()),
                        "`gravity` needs [[point_mass]] or [[body]] entries to act on",
                        "with a [mass_matrix], write the potential as `F = \"...\"`",
                    ));
                };
                if g.get_ref().len() != dim {
                    return Err(self.wrong_size(
                        &g,
                        "gravity",
                        dim,
                        "one entry per world axis, as many as the masses' positions have",
                    ));
                }
                Some(Spanned {
                    value: self.exprs(g.get_ref(), names, Allow::Constants("`gravity`"))?,
                    span: span(g.span()),
                })
            }
        };
        Ok(Potential {
            f,
            gravity,
            span: header,
        })
    }

    fn numbers(&self, v: &Numbers, key: &str, len: usize, hint: &str) -> Result<Spanned<Vec<f64>>> {
        if v.get_ref().len() != len {
            return Err(self.wrong_size(v, key, len, hint));
        }
        let value = v
            .get_ref()
            .iter()
            .map(|x| self.finite(x).map(|x| x.value))
            .collect::<Result<_>>()?;
        Ok(Spanned {
            value,
            span: span(v.span()),
        })
    }
}
