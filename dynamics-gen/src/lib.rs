//! Description files -> symbolic model -> specialized Rust source.
//!
//! Pipeline: [`desc`] parses a TOML description into a spanned AST, [`model`] lowers it
//! into the hash-consed expression DAG of [`expr`] and derives the dynamics terms, and
//! [`emit`] writes Rust for them. [`Config`] is the build-script front end (the `systems`
//! crate's `build.rs` generates every description of a folder with it); [`interpreted`]
//! evaluates a model with no generated code; the `casadi` feature adds an independent
//! CasADi oracle of the same terms.
//!
//! A description read and derived directly (what `underactuated eval FILE` does); a cart
//! with a pole measured from the horizontal, as in the guide's template:
//!
//! ```
//! let text = r#"
//! [system]
//! name = "CartPole"
//! doc = "A cart with a passive pole."
//! source = "a doctest"
//!
//! [coordinates]
//! active = ["x"]
//! passive = "th"
//!
//! [parameters]
//! mc = { value = 1.0, unit = "kg" }
//! mp = { value = 0.2, unit = "kg" }
//! l = { value = 0.5, unit = "m" }
//! g = { value = 9.81, unit = "m/s^2" }
//!
//! [[point_mass]]
//! mass = "mc"
//! position = ["x", "0"]
//!
//! [[point_mass]]
//! mass = "mp"
//! position = ["x + l * cos(th)", "l * sin(th)"]
//!
//! [potential]
//! gravity = ["0", "-g"]
//! "#;
//! let model = dynamics_gen::model::load("cart-pole.toml", text).unwrap();
//! let t = model.evaluate(&[0.0], 0.3, &[0.0], 0.0).unwrap();
//! assert!((t.m11[0][0] - 1.2).abs() < 1e-12);                    // mc + mp
//! assert!((t.f - 0.2 * 9.81 * 0.5 * 0.3f64.sin()).abs() < 1e-12); // mp g l sin(th)
//! ```

#![warn(missing_docs)]
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod body;
#[cfg(feature = "casadi")]
pub mod casadi;
pub mod check;
pub mod conventions;
pub mod cse;
pub mod desc;
pub mod diff;
pub mod drawing;
pub mod drawn;
pub mod emit;
pub mod eval;
pub mod expand;
pub mod expr;
pub mod hash;
pub mod hoist;
pub mod interpreted;
#[cfg(feature = "jit")]
pub mod jit;
pub mod model;
pub mod num;
pub mod pipeline;
pub mod tape;
pub mod trig;
pub mod urdf;

pub use desc::{DescError, ErrorKind};
pub use emit::{Emitted, FnStats, Stats, Trig};
pub use model::Model;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Errors of the build-time entry points.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem in a description, located in its file.
    #[error("{0}")]
    Description(Box<DescError>),
    /// A file could not be read or written (said once: the I/O error is part of the
    /// message, not a separate cause).
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// Two descriptions would generate the same module or type.
    #[error("{0}")]
    Conflict(String),
}

impl From<DescError> for Error {
    fn from(e: DescError) -> Self {
        Error::Description(Box::new(e))
    }
}

/// Wall-clock time of each stage of one generation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Checking the text and parsing it into a [`desc::Description`] (with a `[urdf]`
    /// table, reading and parsing the URDF file too).
    pub parse: Duration,
    /// Lowering, deriving and checking the [`Model`].
    pub derive: Duration,
    /// Writing and formatting the Rust source.
    pub emit: Duration,
}

/// The result of generating one description.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The checked symbolic model the code was generated from.
    pub model: Model,
    /// Formatted Rust source.
    pub code: String,
    /// Sizes of the generated functions (operations before and after CSE).
    pub stats: Stats,
    /// How long each stage took.
    pub timings: Timings,
    /// Files read besides the description itself (a `[urdf]` table's URDF file).
    pub inputs: Vec<PathBuf>,
}

/// Parses, derives and emits one description given as text (`path` is for messages and
/// names the command-line system after its file stem; a `[urdf]` table's file is read
/// relative to its folder).
#[allow(clippy::result_large_err)]
pub fn generate(path: &str, text: &str) -> Result<Generated, DescError> {
    generate_with(path, text, Options::default())
}

/// Choices of the generated code that [`generate`] makes one way; the race measures each
/// against the other way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// How `sin` and `cos` are computed (default: `dynamics_api::trig`).
    pub trig: Trig,
    /// `B` and `A` of one or two active coordinates with one division (default: true; see
    /// `Model::from_description_with`).
    pub one_division: bool,
    /// The code is for a crate with `std` (default: true). False leaves out the one method
    /// that allocates, `System::parameters` (a `Vec`, which `dynamics-api` declares with its
    /// `std` feature only), so that the file compiles in a `#![no_std]` crate.
    pub std: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            trig: Trig::default(),
            one_division: true,
            std: true,
        }
    }
}

/// [`generate`], with the choices of `options`.
#[allow(clippy::result_large_err)]
pub fn generate_with(path: &str, text: &str, options: Options) -> Result<Generated, DescError> {
    let t0 = Instant::now();
    check_text(path, text)?;
    check_stem(path, text)?;
    let desc = desc::parse(path, text)?;
    let t1 = Instant::now();
    let model = Model::from_description_with(&desc, options.one_division)?;
    let t2 = Instant::now();
    let Emitted { code, stats } = emit::emit_for(&model, options.trig, options.std);
    if stats.non_finite {
        return Err(DescError::new(
            ErrorKind::InvalidValue,
            &desc.path,
            &desc.text,
            desc.potential.span,
            "a constant of the generated linearization overflows (F or M has constants or exponents too large for their second derivatives)",
            "scale the constants and exponents down (the derivation multiplies them)",
        ));
    }
    let t3 = Instant::now();
    Ok(Generated {
        model,
        code,
        stats,
        inputs: desc.urdf.iter().map(|u| u.path.clone()).collect(),
        timings: Timings {
            parse: t1 - t0,
            derive: t2 - t1,
            emit: t3 - t2,
        },
    })
}

/// Largest description file read, in bytes.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// Reads a description file: an I/O error names the path once; a file that is not UTF-8
/// or is larger than [`MAX_FILE_BYTES`] is a located error.
pub fn read_description(path: &Path) -> Result<String, Error> {
    let name = path.display().to_string();
    let bytes = match safe_io::read(path, MAX_FILE_BYTES) {
        Ok(b) => b,
        Err(safe_io::Error::TooLarge { size, .. }) => {
            return Err(DescError::new(
                ErrorKind::TooLarge,
                &name,
                "",
                desc::Span::default(),
                format!("the file has {size} bytes; descriptions are limited to {MAX_FILE_BYTES}"),
                "split the expressions into lumped parameters",
            )
            .into())
        }
        Err(safe_io::Error::Io { source, .. }) => {
            return Err(Error::Io {
                path: path.into(),
                error: source,
            })
        }
        Err(e) => {
            return Err(Error::Io {
                path: path.into(),
                error: std::io::Error::other(
                    e.to_string()
                        .trim_start_matches(&format!("{name}: "))
                        .to_string(),
                ),
            })
        }
    };
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bad = e.as_bytes()[at];
        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
        DescError::new(
            ErrorKind::Syntax,
            &name,
            &text,
            desc::Span {
                start: at,
                end: at + '\u{FFFD}'.len_utf8(),
            },
            format!("the file is not valid UTF-8 (byte 0x{bad:02x} here)"),
            "save the description as UTF-8 text",
        )
        .into()
    })
}

/// Checks of the raw text that come before TOML: bare carriage returns as line ends.
#[allow(clippy::result_large_err)]
fn check_text(path: &str, text: &str) -> Result<(), DescError> {
    let bytes = text.as_bytes();
    if let Some(at) =
        (0..bytes.len()).find(|&i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
    {
        return Err(DescError::new(
            ErrorKind::Syntax,
            path,
            text,
            desc::Span { start: at, end: at + 1 },
            "a line ends with a bare carriage return (CR without LF); TOML needs LF or CRLF line endings",
            "save the file with Unix (LF) or Windows (CRLF) line endings",
        ));
    }
    Ok(())
}

/// Checks that the file stem of `path` (the command-line name, and with `-` as `_` the
/// module name in generated code) is a Rust identifier that is not a keyword: a stem holding
/// a newline or other characters would otherwise be pasted into the generated code's header
/// lines and the registry.
#[allow(clippy::result_large_err)]
fn check_stem(path: &str, text: &str) -> Result<(), DescError> {
    let stem = model::cli_name(path);
    let module = module_name(&stem);
    let ok = module
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && module
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
        && module != "_"
        && syn::parse_str::<syn::Ident>(&module).is_ok();
    if ok {
        return Ok(());
    }
    let first_line = text.find('\n').unwrap_or(text.len());
    Err(DescError::new(
        ErrorKind::InvalidValue,
        &path.escape_debug().to_string(),
        text,
        desc::Span {
            start: 0,
            end: first_line.min(1),
        },
        format!(
            "the file name {:?} does not give a system name: its stem, with `-` as `_`, must be a Rust identifier (ASCII letters, digits, `_`, not starting with a digit, not a keyword)",
            stem
        ),
        "rename the file, for example to my-system.toml",
    ))
}

/// Reads, checks and lowers one description file into its symbolic model (no code
/// generation): what `eval` of a file uses.
pub fn load_file(path: &Path) -> Result<Model, Error> {
    let text = read_description(path)?;
    let name = path.display().to_string();
    check_text(&name, &text)?;
    Ok(model::load(&name, &text)?)
}

/// Reads and generates one description file.
pub fn generate_file(path: &Path) -> Result<Generated, Error> {
    generate_file_with(path, Options::default())
}

/// [`generate_file`], with the choices of `options`.
pub fn generate_file_with(path: &Path, options: Options) -> Result<Generated, Error> {
    let text = read_description(path)?;
    Ok(generate_with(&path.display().to_string(), &text, options)?)
}

/// The Rust module name of a command-line name: `rotary-pendulum` -> `rotary_pendulum`.
fn module_name(cli_name: &str) -> String {
    cli_name.replace('-', "_")
}

/// Build-script front end, after `prost-build`'s `Config`: generate every description of a
/// folder into `OUT_DIR`, one module per system plus a registry to `include!`.
#[derive(Debug, Clone, Default)]
pub struct Config {
    out_dir: Option<PathBuf>,
    rerun: bool,
    exclude: Vec<String>,
    only: Option<Vec<String>>,
    std: bool,
}

impl Config {
    /// A configuration writing into `OUT_DIR` and printing `rerun-if-changed` lines.
    pub fn new() -> Config {
        Config {
            out_dir: None,
            rerun: true,
            exclude: Vec::new(),
            only: None,
            std: true,
        }
    }

    /// Generates only the descriptions with these file stems (default: every one).
    pub fn only<I: IntoIterator<Item = S>, S: Into<String>>(&mut self, stems: I) -> &mut Self {
        self.only = Some(stems.into_iter().map(Into::into).collect());
        self
    }

    /// Whether the including crate has `std` (default: yes); `false` generates code for a
    /// `#![no_std]` crate ([`Options::std`]). The registry (`systems.rs`, the erased systems)
    /// needs `std` and is not written without it.
    pub fn std(&mut self, on: bool) -> &mut Self {
        self.std = on;
        self
    }

    /// Where to write (default: the `OUT_DIR` environment variable).
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (default: yes).
    pub fn rerun_if_changed(&mut self, on: bool) -> &mut Self {
        self.rerun = on;
        self
    }

    /// Leaves out the descriptions with these file stems (for example systems behind a cargo
    /// feature).
    pub fn exclude<I: IntoIterator<Item = S>, S: Into<String>>(&mut self, stems: I) -> &mut Self {
        self.exclude.extend(stems.into_iter().map(Into::into));
        self
    }

    /// Generates every `*.toml` in `dir` (sorted by name), writes `<module>.rs` for each and
    /// `systems.rs`, the registry, into the output folder. Files are written only when their
    /// content changes.
    pub fn compile_dir(&self, dir: &Path) -> Result<Vec<Generated>, Error> {
        let out = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default()),
        };
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |error| Error::Io { path, error }
        };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io(dir))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter(|p| {
                let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned());
                let stem = stem.unwrap_or_default();
                !self.exclude.contains(&stem)
                    && self.only.as_ref().is_none_or(|only| only.contains(&stem))
            })
            .collect();
        files.sort();
        if self.rerun {
            println!("cargo:rerun-if-changed={}", dir.display());
        }
        let mut all = Vec::new();
        for f in &files {
            check_stem(&f.display().to_string(), "")?;
            if self.rerun {
                println!("{}", rerun_line(f)?);
            }
            let options = Options {
                std: self.std,
                ..Options::default()
            };
            let g = generate_file_with(f, options)?;
            if self.rerun {
                for input in &g.inputs {
                    println!("{}", rerun_line(input)?);
                }
            }
            if all
                .iter()
                .any(|o: &Generated| o.model.type_name == g.model.type_name)
            {
                return Err(Error::Conflict(format!(
                    "{}: type name `{}` is used by another description",
                    f.display(),
                    g.model.type_name
                )));
            }
            let path = out.join(format!("{}.rs", module_name(&g.model.cli_name)));
            write_if_changed(&path, &g.code).map_err(io(&path))?;
            all.push(g);
        }
        if self.std {
            let registry = registry(&all);
            let path = out.join("systems.rs");
            write_if_changed(&path, &registry).map_err(io(&path))?;
        }
        Ok(all)
    }
}

/// The `cargo:rerun-if-changed` line of `path`; a path holding a line break (which would end
/// the line and start another cargo directive) is refused.
fn rerun_line(path: &Path) -> Result<String, Error> {
    let p = path.display().to_string();
    if p.chars().any(char::is_control) {
        return Err(Error::Conflict(format!(
            "{}: a path with control characters cannot be given to cargo",
            p.escape_debug()
        )));
    }
    Ok(format!("cargo:rerun-if-changed={p}"))
}

fn write_if_changed(path: &Path, text: &str) -> std::io::Result<()> {
    if safe_io::read_string(path, MAX_GENERATED_BYTES)
        .ok()
        .as_deref()
        == Some(text)
    {
        return Ok(());
    }
    safe_io::write(path, text.as_bytes()).map_err(std::io::Error::other)
}

/// Largest generated file compared before it is rewritten.
const MAX_GENERATED_BYTES: u64 = 256 << 20;

/// The registry: one module per system, re-exports, `NAMES`, `visit`, and the erased
/// `erased` and `REGISTRY` for the command line.
fn registry(all: &[Generated]) -> String {
    use quote::{format_ident, quote};
    let mods: Vec<_> = all
        .iter()
        .map(|g| format_ident!("{}", module_name(&g.model.cli_name)))
        .collect();
    let files: Vec<String> = all
        .iter()
        .map(|g| format!("/{}.rs", module_name(&g.model.cli_name)))
        .collect();
    let tys: Vec<_> = all
        .iter()
        .map(|g| format_ident!("{}", g.model.type_name))
        .collect();
    let params: Vec<_> = all
        .iter()
        .map(|g| format_ident!("{}Params", g.model.type_name))
        .collect();
    let names: Vec<&str> = all.iter().map(|g| g.model.cli_name.as_str()).collect();
    let ns: Vec<_> = all
        .iter()
        .map(|g| proc_macro2::Literal::usize_unsuffixed(g.model.n_active()))
        .collect();
    let docs: Vec<String> = all.iter().map(|g| emit::doc_text(&g.model.doc)).collect();
    let file = quote! {
        #(
            #[doc = #docs]
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::too_many_lines, clippy::neg_multiply, clippy::unnecessary_cast)]
            pub mod #mods {
                include!(concat!(env!("OUT_DIR"), #files));
            }
            pub use #mods::{#tys, #params};
        )*

        /// Command-line names of every generated system.
        pub const NAMES: &[&str] = &[#(#names),*];

        /// Calls `visitor` with the default-parameter system named `name`, if there is one.
        pub fn visit<V: dynamics_api::Visitor>(name: &str, visitor: V) -> Option<V::Output> {
            match name {
                #(#names => Some(visitor.visit::<#ns, _>(&#tys::default())),)*
                _ => None,
            }
        }

        /// The default-parameter system named `name`, its type erased (see
        /// [`dynamics_api::erased`]); `None` for an unknown name.
        pub fn erased(name: &str) -> Option<dynamics_api::AnySystem> {
            match name {
                #(#names => dynamics_api::AnySystem::new(#tys::default()),)*
                _ => None,
            }
        }

        /// Every system here, for the command line.
        pub const REGISTRY: dynamics_api::Registry = dynamics_api::Registry {
            names: NAMES,
            get: erased,
        };
    };
    let parsed: syn::File = syn::parse2(file).unwrap_or_else(|_| syn::File {
        shebang: None,
        attrs: vec![],
        items: vec![],
    });
    format!(
        "// @generated by dynamics-gen. Do not edit.\n{}",
        prettyplease::unparse(&parsed)
    )
}
