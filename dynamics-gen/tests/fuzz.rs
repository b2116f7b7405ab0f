//! A fuzz harness on stable Rust: descriptions generated from the expression grammar
//! (pathological sizes, exponents and nestings included) and byte-level mutations of a valid
//! file, through the whole generator. Each case must give a success or a located error, with
//! no panic or stack overflow, within the normal form's work budget.
//!
//! Short by default (a few seconds); the long mode is
//! `PROPTEST_CASES=100000 cargo test --release -p dynamics-gen --test fuzz`.

use dynamics_gen::expand::DEFAULT_EXPAND_BUDGET;
use dynamics_gen::generate;
use proptest::prelude::*;
use std::time::{Duration, Instant};

const ROTARY: &str = include_str!("../../systems/descriptions/rotary-pendulum.toml");

/// Cases per property: `PROPTEST_CASES` if set, else a short run.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(64);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn leaf() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(vec!["theta", "phi", "gamma1", "gamma2", "gamma3", "gamma4", "pi"])
            .prop_map(str::to_string),
        2 => prop::sample::select(vec![
            "0", "1", "2", "0.5", "3", "1e-3", "1e200", "1e308", "1e-320", "123456789012345678901234567890",
            "0.1", "1e10", "20000",
        ])
        .prop_map(str::to_string),
        1 => prop::sample::select(vec!["thta", "x", "sin", "1e", "..", "theta_dot"]).prop_map(str::to_string),
    ]
}

/// Expressions from the grammar: sums, products, quotients, powers, signs, calls.
fn expr() -> impl Strategy<Value = String> {
    leaf().prop_recursive(6, 64, 4, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/"]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            inner.clone().prop_map(|a| format!("({a})")),
            inner.clone().prop_map(|a| format!("-{a}")),
            (
                prop::sample::select(vec!["sin", "cos", "tan", "sqrt", "exp", "ln", "foo"]),
                inner.clone()
            )
                .prop_map(|(f, a)| format!("{f}({a})")),
            (
                inner.clone(),
                prop::sample::select(vec![
                    "2", "3", "8", "9", "24", "50", "1000", "20000", "1e10", "1e200", "-1", "-2",
                    "0.5", "1/3", "(-1)", "theta",
                ])
            )
                .prop_map(|(a, e)| format!("({a})^{e}")),
        ]
    })
}

/// Pathological sizes: long sums and products, deep nestings of calls and parentheses.
fn big() -> impl Strategy<Value = String> {
    prop_oneof![
        (
            1usize..1200,
            prop::sample::select(vec![" + ", " * ", " - ", " / "])
        )
            .prop_map(|(n, op)| vec!["gamma4 * cos(theta)"; n].join(op)),
        (
            1usize..260,
            prop::sample::select(vec!["cos(", "sin(", "(", "-(", "sqrt("])
        )
            .prop_map(|(n, f)| format!("gamma4 * {}theta{}", f.repeat(n), ")".repeat(n))),
        (1usize..40).prop_map(|n| format!(
            "gamma4 * {}",
            (1..=n)
                .map(|k| format!("(1 + cos({k}*theta))"))
                .collect::<Vec<_>>()
                .join(" * ")
        )),
        (1u32..100_000).prop_map(|n| format!("gamma4 * cos(theta)^{n}")),
    ]
}

fn with_exprs(m11: &str, m12: &str, m22: &str, f: &str) -> String {
    ROTARY
        .replace(
            "M11 = [[\"gamma1 + gamma2 * cos(theta)^2\"]]",
            &format!("M11 = [[\"{m11}\"]]"),
        )
        .replace(
            "M12 = [\"gamma3 * sin(theta)\"]",
            &format!("M12 = [\"{m12}\"]"),
        )
        .replace("M22 = \"gamma2\"", &format!("M22 = \"{m22}\""))
        .replace("F = \"gamma4 * sin(theta)\"", &format!("F = \"{f}\""))
}

/// A valid description's tapes (the generated code's statements lowered): every statement
/// lowers, and, with the `jit` feature, the compiled tapes give the interpreter's bits.
fn tapes_agree(model: &dynamics_gen::Model) {
    let tapes = dynamics_gen::emit::tapes(model).expect("every emitted statement lowers");
    let base = tapes.base(&model.params.iter().map(|p| p.value).collect::<Vec<_>>());
    let states: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            (0..tapes.n_state)
                .map(|i| ((i * 7 + k * 3) % 11) as f64 * 0.37 - 1.6)
                .collect()
        })
        .collect();
    for st in &states {
        let x = tapes.terms.eval(&base, st);
        assert_eq!(x.len(), tapes.terms.outputs().len());
    }
    #[cfg(feature = "jit")]
    {
        let all = tapes.all();
        let list: Vec<&dynamics_gen::tape::Tape> = all.iter().map(|(_, t)| *t).collect();
        let code = dynamics_gen::jit::compile(&list).expect("the tapes compile");
        for st in &states {
            for (i, t) in list.iter().enumerate() {
                let want = t.eval(&base, st);
                let mut got = vec![0.0; want.len()];
                code.call(i, &base, st, &mut got);
                for (a, b) in want.iter().zip(&got) {
                    assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
                }
            }
        }
    }
}

/// Runs the generator on `text` in a 2 MiB stack and checks the outcome.
fn check(text: String) -> Result<(), TestCaseError> {
    let lines = text.split(['\n', '\r']).count();
    let t0 = Instant::now();
    let (outcome, text) = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let r = generate("fuzz.toml", &text).map(|g| {
                tapes_agree(&g.model);
                (g.model.graph.expand_budget, g.code.len())
            });
            (r, text)
        })
        .unwrap()
        .join()
        .map_err(|_| TestCaseError::fail("the generator panicked"))?;
    let took = t0.elapsed();
    if took > Duration::from_secs(5) {
        eprintln!(
            "slow case ({took:?}): {}",
            text.chars().take(300).collect::<String>()
        );
    }
    match outcome {
        Ok((budget, code)) => {
            prop_assert!(budget.used <= DEFAULT_EXPAND_BUDGET);
            prop_assert!(code > 0);
        }
        Err(e) => {
            prop_assert!(!e.message.trim().is_empty(), "empty message: {e:?}");
            prop_assert_eq!(&e.path, "fuzz.toml");
            prop_assert!(
                e.line >= 1 && e.line <= lines.max(1),
                "line {} of {}",
                e.line,
                lines
            );
            prop_assert!(e.column >= 1);
            let shown = e.to_string();
            let at = format!("fuzz.toml:{}:{}", e.line, e.column);
            prop_assert!(shown.contains(&at), "{}", shown);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn grammar_descriptions_give_a_result_or_a_located_error(
        m11 in prop_oneof![3 => Just("gamma1 + gamma2 * cos(theta)^2".to_string()), 1 => expr()],
        m12 in prop_oneof![3 => Just("gamma3 * sin(theta)".to_string()), 1 => expr()],
        m22 in prop_oneof![3 => Just("gamma2".to_string()), 1 => expr()],
        f in prop_oneof![2 => expr(), 1 => big()],
    ) {
        check(with_exprs(&m11, &m12, &m22, &f))?;
    }

    #[test]
    fn mutated_files_give_a_result_or_a_located_error(
        edits in prop::collection::vec((0usize..ROTARY.len(), 0u8..4, any::<u8>()), 1..8),
    ) {
        let mut bytes = ROTARY.as_bytes().to_vec();
        for (at, op, b) in edits {
            let at = at.min(bytes.len().saturating_sub(1));
            match op {
                0 => { bytes.remove(at); }
                1 => {
                    const PICK: &[u8] = b" +-*/^()[]{}=\"\n\r#,.e0123456789";
                    bytes.insert(at, PICK[b as usize % PICK.len()]);
                }
                2 => bytes[at] = b,
                _ => {
                    let end = (at + b as usize % 40).min(bytes.len());
                    let chunk = bytes[at..end].to_vec();
                    bytes.splice(at..at, chunk);
                }
            }
        }
        // The generator takes text: invalid UTF-8 is the file reader's error (tested in the CLI).
        let text = String::from_utf8_lossy(&bytes).into_owned();
        check(text)?;
    }
}
