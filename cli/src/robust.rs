//! `--robust "m1=10% m2=10%"`: the box of plant parameters the catch must hold on, as the
//! plants at its corners (each parameter at its low or high end), on which the basin's
//! samples are simulated (`controller::roa::estimate_on`).

use anyhow::{bail, Context, Result};
use dynamics_api::System;

/// Most parameters in a box (its corners are `2^k` plants).
pub const MAX_PARAMS: usize = 8;

/// The half-widths of the box: `(parameter index, half-width)`, from `NAME=P%` (relative
/// to the model's value) or `NAME=D` (absolute, in the parameter's unit).
pub fn parse<const N: usize, S: System<N>>(s: &S, text: &str) -> Result<Vec<(usize, f64)>> {
    let info = s.info();
    let values = s.parameters();
    let mut out: Vec<(usize, f64)> = Vec::new();
    for item in text.split_whitespace() {
        let Some((name, width)) = item.split_once('=') else {
            bail!("--robust: `{item}` is not NAME=WIDTH (for example m1=10% or m1=0.02)");
        };
        let Some(k) = info.params.iter().position(|p| p.name == name) else {
            let names: Vec<&str> = info.params.iter().map(|p| p.name).collect();
            bail!(
                "--robust: {} has no parameter `{name}` (its parameters: {})",
                info.name,
                names.join(", ")
            );
        };
        if out.iter().any(|(j, _)| *j == k) {
            bail!("--robust: `{name}` is given twice");
        }
        let (number, relative) = match width.strip_suffix('%') {
            Some(p) => (p, true),
            None => (width, false),
        };
        let w: f64 = number
            .parse()
            .with_context(|| format!("--robust: `{width}` is not a number (of `{name}`)"))?;
        let w = if relative {
            w / 100.0 * values[k].abs()
        } else {
            w
        };
        if !(w.is_finite() && w > 0.0 && (!relative || w < values[k].abs())) {
            bail!(
                "--robust: `{item}`: the half-width must be finite and > 0{}",
                if relative { ", and below 100%" } else { "" }
            );
        }
        out.push((k, w));
    }
    if out.is_empty() {
        bail!("--robust: no parameters (give NAME=WIDTH items, for example m1=10%)");
    }
    if out.len() > MAX_PARAMS {
        bail!(
            "--robust: {} parameters; at most {MAX_PARAMS} (the box's corners are 2^k plants)",
            out.len()
        );
    }
    Ok(out)
}

/// The plants at the corners of the box `widths` around the model's parameters.
pub fn corners<const N: usize, S: System<N>>(s: &S, widths: &[(usize, f64)]) -> Result<Vec<S>> {
    let base = s.parameters();
    (0..1usize << widths.len())
        .map(|c| {
            let mut p = base.clone();
            for (b, &(k, w)) in widths.iter().enumerate() {
                p[k] += if c >> b & 1 == 1 { w } else { -w };
            }
            s.with_parameters(&p).with_context(|| {
                format!(
                    "--robust: {} cannot be rebuilt with other parameters",
                    s.info().name
                )
            })
        })
        .collect()
}
