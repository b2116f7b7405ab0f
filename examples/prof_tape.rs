//! Calls `terms` of one system in a loop, generated, compiled or interpreted, for a profiler
//! that counts instructions (callgrind):
//! `valgrind --tool=callgrind target/release/examples/prof_tape rotary-pendulum compiled 1000000`
//! (less a run of 0 calls, which leaves the loading).

use dynamics_api::{System, Vector, Visitor};
use dynamics_gen::interpreted::{Interpreted, Mode};
use std::hint::black_box;

struct Run {
    mode: String,
    calls: usize,
}

impl Visitor for Run {
    type Output = f64;

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> f64 {
        let name = s.info().name;
        let path = format!(
            "{}/systems/descriptions/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let model = dynamics_gen::load_file(std::path::Path::new(&path)).expect("a description");
        let q1 = Vector::<N>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
        let q1dot = Vector::<N>::from_fn(|i, _| -0.2 + 0.05 * i as f64);
        let call = |sys: &dyn Fn() -> f64| (0..self.calls).map(|_| sys()).sum::<f64>();
        let at = |t: &dyn Fn(&Vector<N>, f64, &Vector<N>, f64) -> f64| {
            call(&|| {
                t(
                    black_box(&q1),
                    black_box(0.7),
                    black_box(&q1dot),
                    black_box(-0.4),
                )
            })
        };
        match self.mode.as_str() {
            "generated" => at(&|a, b, c, d| s.terms(a, b, c, d).energy),
            mode => {
                let m = if mode == "compiled" {
                    Mode::Compile
                } else {
                    Mode::Interpret
                };
                let t = Interpreted::<N>::with_mode(&model, m).expect("a model");
                at(&|a, b, c, d| t.terms(a, b, c, d).energy)
            }
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 4 {
        eprintln!("usage: prof_tape SYSTEM generated|compiled|interpreted CALLS");
        std::process::exit(2);
    }
    let calls = a[3].parse().expect("a count of calls");
    let sum = systems::visit(
        &a[1],
        Run {
            mode: a[2].clone(),
            calls,
        },
    )
    .expect("a system");
    println!("{sum}");
}
