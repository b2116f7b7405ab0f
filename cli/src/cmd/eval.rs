//! `eval SYSTEM-OR-FILE`: every term at one state, from the generated code or from the
//! description's symbolic model directly.

use anyhow::{bail, Context};
use dynamics_api::{System, Vector, Visitor};
use serde_json::{json, Value};
use std::path::Path;

/// Arguments of `eval`.
#[derive(clap::Args)]
pub struct Args {
    /// A system name (see `underactuated systems`) or a description file.
    pub target: String,
    /// Active coordinates, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub q1: Vec<f64>,
    /// Passive coordinate.
    #[arg(long, allow_hyphen_values = true)]
    pub q2: f64,
    /// Active velocities, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub q1dot: Vec<f64>,
    /// Passive velocity.
    #[arg(long, allow_hyphen_values = true)]
    pub q2dot: f64,
}

fn matrix_rows<'a>(rows: impl Iterator<Item = Vec<f64>> + 'a) -> Value {
    Value::Array(rows.map(|r| json!(r)).collect())
}

struct EvalVisitor<'a>(&'a Args);

impl Visitor for EvalVisitor<'_> {
    type Output = anyhow::Result<Value>;

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        system: &S,
    ) -> Self::Output {
        let a = self.0;
        if a.q1.len() != N || a.q1dot.len() != N {
            bail!(
                "{} has {N} active coordinate(s) ({}): --q1 and --q1dot need {N} comma-separated values each",
                system.info().name,
                system.info().active.join(", ")
            );
        }
        let t = system.terms(
            &Vector::<N>::from_column_slice(&a.q1),
            a.q2,
            &Vector::<N>::from_column_slice(&a.q1dot),
            a.q2dot,
        );
        let rows = |m: &dynamics_api::Matrix<N>| {
            matrix_rows((0..N).map(|i| m.row(i).iter().copied().collect()))
        };
        Ok(json!({
            "M11": rows(&t.m11),
            "M12": t.m12.iter().collect::<Vec<_>>(),
            "M22": t.m22,
            "h1": t.h1.iter().collect::<Vec<_>>(),
            "h2": t.h2,
            "B": rows(&t.b),
            "A": t.a.iter().collect::<Vec<_>>(),
            "F": t.potential,
            "E": t.energy,
        }))
    }
}

/// Prints one JSON object with every term at the given state. A system name evaluates the
/// generated code; a file evaluates its symbolic model directly, with no code generation.
pub fn run(args: &Args) -> anyhow::Result<()> {
    for (name, v) in [("--q1", &args.q1), ("--q1dot", &args.q1dot)] {
        if v.iter().any(|x| !x.is_finite()) {
            bail!("{name} must be finite");
        }
    }
    if !args.q2.is_finite() || !args.q2dot.is_finite() {
        bail!("--q2 and --q2dot must be finite");
    }
    let path = Path::new(&args.target);
    // A path (a `.toml` name, a separator, or an existing file) is a description file.
    let is_file = path.extension().is_some_and(|e| e == "toml")
        || args.target.contains(std::path::MAIN_SEPARATOR)
        || args.target.contains('/')
        || path.is_file();
    let value = if is_file {
        let model = dynamics_gen::load_file(path)?;
        let n = model.n_active();
        let e = model.evaluate(&args.q1, args.q2, &args.q1dot, args.q2dot).with_context(|| {
            format!("{} has {n} active coordinate(s): --q1 and --q1dot need {n} comma-separated values each", args.target)
        })?;
        json!({
            "M11": e.m11, "M12": e.m12, "M22": e.m22, "h1": e.h1, "h2": e.h2,
            "B": e.b, "A": e.a, "F": e.f, "E": e.e,
        })
    } else {
        super::built(&args.target)?.visit(EvalVisitor(args))?
    };
    let bad = non_finite(&value, "");
    if !bad.is_empty() {
        bail!(
            "the terms are not finite at this state: {} (the state or the system is out of range)",
            bad.join(", ")
        );
    }
    println!("{value}");
    Ok(())
}

/// The names (with indices) of the entries of `v` that are not finite numbers; JSON writes
/// NaN and infinity as `null`.
fn non_finite(v: &Value, name: &str) -> Vec<String> {
    match v {
        Value::Null => vec![name.to_string()],
        Value::Number(n) if !n.as_f64().is_some_and(f64::is_finite) => vec![name.to_string()],
        Value::Array(a) => a
            .iter()
            .enumerate()
            .flat_map(|(i, x)| non_finite(x, &format!("{name}[{i}]")))
            .collect(),
        Value::Object(o) => o.iter().flat_map(|(k, x)| non_finite(x, k)).collect(),
        _ => vec![],
    }
}
