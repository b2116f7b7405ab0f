//! Where the time from a description file to its compiled tapes goes: reading and deriving
//! the model, lowering the tapes (the emitter and the statements parsed back), compiling the
//! ones `Interpreted` compiles (`terms` and `potential`), and, for comparison, all of them.
//!
//! `cargo run -p dynamics-gen --release --features jit --example load_time -- FILE.toml...`

use std::time::Instant;

fn main() {
    for path in std::env::args().skip(1) {
        let t0 = Instant::now();
        let model = dynamics_gen::load_file(std::path::Path::new(&path)).expect("a description");
        let t1 = Instant::now();
        let tapes = dynamics_gen::emit::tapes(&model).expect("tapes");
        let t2 = Instant::now();
        #[cfg(feature = "jit")]
        let compiled = dynamics_gen::jit::compile(&[&tapes.terms, &tapes.potential])
            .expect("compiled")
            .bytes();
        #[cfg(not(feature = "jit"))]
        let compiled = 0;
        let t3 = Instant::now();
        #[cfg(feature = "jit")]
        let all_bytes = {
            let all = tapes.all();
            let list: Vec<&dynamics_gen::tape::Tape> = all.iter().map(|(_, t)| *t).collect();
            dynamics_gen::jit::compile(&list).expect("compiled").bytes()
        };
        #[cfg(not(feature = "jit"))]
        let all_bytes = 0;
        let t4 = Instant::now();
        let instrs = tapes.terms.instrs().len() + tapes.potential.instrs().len();
        let all: usize = tapes.all().iter().map(|(_, t)| t.instrs().len()).sum();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        println!(
            "{path}: derive {:.1} ms, tapes {:.1} ms; compile terms and potential {:.1} ms ({instrs} instructions, {compiled} bytes); every tape {:.1} ms ({all} instructions, {all_bytes} bytes)",
            ms(t0, t1),
            ms(t1, t2),
            ms(t2, t3),
            ms(t3, t4)
        );
    }
}
