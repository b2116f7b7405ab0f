//! `import FILE.urdf --passive J --active J1,J2`: the description a URDF file becomes, with
//! `[[body]]` entries, printed so that it can be read and edited.

use anyhow::bail;
use dynamics_gen::urdf::{import, Tree, Where};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `import`.
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    pub file: PathBuf,
    /// The passive joint (revolute or continuous): q2.
    #[arg(long)]
    pub passive: String,
    /// Every other moving joint, comma-separated, in order: q1.
    #[arg(long, value_delimiter = ',', required = true)]
    pub active: Vec<String>,
    /// Gravity in the world frame (the URDF's root link frame), m/s^2.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,0,-9.81"
    )]
    pub gravity: Vec<f64>,
}

/// Prints the equivalent description of a URDF file.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let [gx, gy, gz] = args.gravity[..] else {
        bail!("--gravity needs 3 comma-separated numbers, as in 0,0,-9.81");
    };
    if !(gx.is_finite() && gy.is_finite() && gz.is_finite()) {
        bail!("--gravity must be finite");
    }
    let path = args.file.display().to_string();
    let text = safe_io::read_string(&args.file, dynamics_gen::urdf::MAX_URDF_BYTES)?;
    let active: Vec<&str> = args.active.iter().map(String::as_str).collect();
    let tree = Tree::parse(&text, &args.passive, &active).map_err(|e| match e.at {
        Where::Urdf(_) => anyhow::anyhow!("{}", e.locate(&path, &text, None)),
        Where::Passive => anyhow::anyhow!("--passive {}: {} ({})", args.passive, e, e.hint),
        Where::Active(i) => anyhow::anyhow!(
            "--active {}: {} ({})",
            args.active.get(i).map_or("", String::as_str),
            e,
            e.hint
        ),
    })?;
    let command = format!(
        "underactuated import {path} --passive {} --active {}",
        args.passive,
        args.active.join(",")
    );
    let file = args
        .file
        .file_name()
        .map_or(path.clone(), |f| f.to_string_lossy().into_owned());
    let out = import::description(&tree, [gx, gy, gz], &file, &command);
    if out.len() as u64 > dynamics_gen::MAX_FILE_BYTES {
        bail!(
            "{path}: the description would have {} bytes, past the {} bytes `generate` reads; the URDF has too many links for one system",
            out.len(),
            dynamics_gen::MAX_FILE_BYTES
        );
    }
    let found = import::dissipation(&tree);
    if found.is_empty() {
        eprintln!("dissipation: the URDF's joints give no <dynamics damping friction>");
    } else {
        let list: Vec<String> = found
            .iter()
            .map(|(n, d, f)| format!("{n:?}: damping {d}, friction {f}"))
            .collect();
        eprintln!(
            "dissipation: from the URDF's <dynamics>, in [dissipation]: {}",
            list.join("; ")
        );
    }
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}
