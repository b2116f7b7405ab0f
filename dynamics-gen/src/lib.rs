//! Description files -> symbolic model -> specialized Rust source.
//!
//! Pipeline: [`desc`] parses a TOML description into a spanned AST, [`model`] lowers it
//! into the hash-consed expression DAG of [`expr`] and derives the dynamics terms, and
//! [`emit`] writes Rust for them.

// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod body;
#[cfg(feature = "casadi")]
pub mod casadi;
pub mod cse;
pub mod desc;
pub mod diff;
pub mod drawing;
pub mod emit;
pub mod eval;
pub mod expand;
pub mod expr;
pub mod hash;
pub mod hoist;
pub mod model;
pub mod num;
pub mod trig;
pub mod urdf;

pub use desc::{DescError, ErrorKind};
pub use emit::{Emitted, FnStats, Stats};
pub use model::Model;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Errors of the build-time entry points.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem in a description, located in its file.
    #[error("{0}")]
    Description(Box<DescError>),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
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
    pub parse: Duration,
    pub derive: Duration,
    pub emit: Duration,
}

/// The result of generating one description.
#[derive(Debug, Clone)]
pub struct Generated {
    pub model: Model,
    /// Formatted Rust source.
    pub code: String,
    pub stats: Stats,
    pub timings: Timings,
    /// Files read besides the description itself (a `[urdf]` table's URDF file).
    pub inputs: Vec<PathBuf>,
}

/// Parses, derives and emits one description given as text (`path` is for messages and
/// names the command-line system after its file stem; a `[urdf]` table's file is read
/// relative to its folder).
#[allow(clippy::result_large_err)]
pub fn generate(path: &str, text: &str) -> Result<Generated, DescError> {
    let t0 = Instant::now();
    let desc = desc::parse(path, text)?;
    let t1 = Instant::now();
    let model = Model::from_description(&desc)?;
    let t2 = Instant::now();
    let Emitted { code, stats } = emit::emit(&model);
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

/// Reads and generates one description file.
pub fn generate_file(path: &Path) -> Result<Generated, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.into(),
        source,
    })?;
    Ok(generate(&path.display().to_string(), &text)?)
}

/// The Rust module name of a command-line name: `rotary-pendulum` -> `rotary_pendulum`.
pub fn module_name(cli_name: &str) -> String {
    cli_name.replace('-', "_")
}

/// Build-script front end, after `prost-build`'s `Config`: generate every description of a
/// folder into `OUT_DIR`, one module per system plus a registry to `include!`.
#[derive(Debug, Clone, Default)]
pub struct Config {
    out_dir: Option<PathBuf>,
    rerun: bool,
}

impl Config {
    /// A configuration writing into `OUT_DIR` and printing `rerun-if-changed` lines.
    pub fn new() -> Config {
        Config {
            out_dir: None,
            rerun: true,
        }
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
            move |source| Error::Io { path, source }
        };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io(dir))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        if self.rerun {
            println!("cargo:rerun-if-changed={}", dir.display());
        }
        let mut all = Vec::new();
        for f in &files {
            if self.rerun {
                println!("cargo:rerun-if-changed={}", f.display());
            }
            let g = generate_file(f)?;
            if self.rerun {
                for input in &g.inputs {
                    println!("cargo:rerun-if-changed={}", input.display());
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
        let registry = registry(&all);
        let path = out.join("systems.rs");
        write_if_changed(&path, &registry).map_err(io(&path))?;
        Ok(all)
    }
}

fn write_if_changed(path: &Path, text: &str) -> std::io::Result<()> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return Ok(());
    }
    std::fs::write(path, text)
}

/// The registry: one module per system, re-exports, `NAMES` and `visit`.
pub fn registry(all: &[Generated]) -> String {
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
    let docs: Vec<String> = all.iter().map(|g| g.model.doc.clone()).collect();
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
