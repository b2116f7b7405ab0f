//! The symbolic core against numbers: on random expressions, the normal form, the
//! derivatives, the trigonometric lowering and the parameter abstraction all evaluate to
//! what they stand for.

use dynamics_gen::expr::{Graph, Id, Sym};
use dynamics_gen::hoist::Abstraction;
use dynamics_gen::num::Num;
use dynamics_gen::trig::TrigLowering;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn real(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random polynomial in sines and cosines of small integer combinations of the symbols,
/// with rational and symbolic coefficients, and the odd quotient.
fn random_expr(g: &mut Graph, rng: &mut Rng, syms: &[Id], depth: u32) -> Id {
    if depth == 0 {
        return match rng.below(3) {
            0 => g.num(Num::rat(rng.below(7) as i128 - 3, 1 + rng.below(3) as i128)),
            _ => syms[rng.below(syms.len() as u64) as usize],
        };
    }
    match rng.below(7) {
        0 | 1 => {
            let a = random_expr(g, rng, syms, depth - 1);
            let b = random_expr(g, rng, syms, depth - 1);
            g.add(a, b)
        }
        2 | 3 => {
            let a = random_expr(g, rng, syms, depth - 1);
            let b = random_expr(g, rng, syms, depth - 1);
            g.mul(a, b)
        }
        4 => {
            let a = random_expr(g, rng, syms, depth - 1);
            g.pow(a, Num::int(2))
        }
        5 => {
            let items: Vec<(Id, Num)> = syms
                .iter()
                .take(2)
                .map(|&s| (s, Num::int([1, 2, -1][rng.below(3) as usize])))
                .collect();
            let arg = g.linear(&items);
            if rng.below(2) == 0 {
                g.sin(arg)
            } else {
                g.cos(arg)
            }
        }
        _ => {
            let a = random_expr(g, rng, syms, depth - 1);
            let two = g.int(2);
            let c = g.cos(a);
            let d = g.add(two, c);
            let e = random_expr(g, rng, syms, depth - 1);
            g.div(e, d)
        }
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn setup() -> (Graph, Vec<Sym>, Vec<Id>) {
    let mut g = Graph::new();
    let mut syms = Vec::new();
    let mut ids = Vec::new();
    for name in ["x", "y", "p"] {
        let (s, id) = g.symbol(name);
        syms.push(s);
        ids.push(id);
    }
    (g, syms, ids)
}

#[test]
fn normal_form_and_derivatives_evaluate_to_what_they_stand_for() {
    let mut rng = Rng(0x9E3779B97F4A7C15);
    for case in 0..300 {
        let (mut g, syms, ids) = setup();
        let e = random_expr(&mut g, &mut rng, &ids, 4);
        let n = g.expand(e);
        let d = g.diff(e, syms[0]);
        let dn = g.diff(n, syms[0]);
        for _ in 0..5 {
            let v: Vec<f64> = (0..g.n_symbols()).map(|_| rng.real(-1.0, 1.0)).collect();
            let (a, b) = (g.eval(e, &v), g.eval(n, &v));
            assert!(
                close(a, b, 1e-9),
                "case {case}: expand changed the value: {a} vs {b} for {}",
                g.display(e)
            );
            let h = 1e-6;
            let mut vp = v.clone();
            vp[0] += h;
            let mut vm = v.clone();
            vm[0] -= h;
            let fd = (g.eval(e, &vp) - g.eval(e, &vm)) / (2.0 * h);
            let (da, dna) = (g.eval(d, &v), g.eval(dn, &v));
            assert!(
                close(da, fd, 1e-5),
                "case {case}: d/dx {da} vs finite difference {fd} for {}",
                g.display(e)
            );
            assert!(
                close(da, dna, 1e-8),
                "case {case}: derivative of the normal form differs"
            );
        }
    }
}

#[test]
fn trig_lowering_and_abstraction_keep_values() {
    let mut rng = Rng(0xD1B54A32D192ED03);
    for case in 0..300 {
        let (mut g, syms, ids) = setup();
        let e = random_expr(&mut g, &mut rng, &ids, 4);
        let e = g.expand(e);
        let mut lowering = TrigLowering::new(&syms[..2]);
        let l = lowering.lower(&mut g, e);
        let mut abs = Abstraction::new(syms[..2].iter().copied());
        let r = abs.rewrite(&mut g, l);
        for _ in 0..5 {
            let mut v: Vec<f64> = (0..g.n_symbols()).map(|_| rng.real(-2.0, 2.0)).collect();
            for &(k, def) in &abs.consts {
                v[k.0 as usize] = g.eval(def, &v);
            }
            let (a, b, c) = (g.eval(e, &v), g.eval(l, &v), g.eval(r, &v));
            assert!(
                close(a, b, 1e-9),
                "case {case}: lowering changed the value: {a} vs {b}"
            );
            assert!(
                close(a, c, 1e-9),
                "case {case}: abstraction changed the value: {a} vs {c}"
            );
        }
    }
}

#[test]
fn abstraction_groups_terms_by_their_state_part() {
    let (mut g, syms, ids) = setup();
    let (x, p) = (ids[0], ids[2]);
    let (_, q) = g.symbol("q");
    let c = g.cos(x);
    let pc = g.product(&[(p, Num::ONE), (q, Num::ONE), (c, Num::ONE)]);
    let qc = g.product(&[(q, Num::int(2)), (c, Num::ONE)]);
    let e = g.add(pc, qc);
    let mut abs = Abstraction::new([syms[0]]);
    let r = abs.rewrite(&mut g, e);
    // p q cos x + q^2 cos x = k0 cos x with k0 = p q + q^2: one constant, one product.
    assert_eq!(abs.consts.len(), 1, "{}", g.display(r));
    let k = g.sym(abs.consts[0].0);
    assert_eq!(r, g.mul(k, c));
}

#[test]
fn lowered_angles_use_only_the_coordinates_sines_and_cosines() {
    let (mut g, syms, ids) = setup();
    let (x, y) = (ids[0], ids[1]);
    let two_x = g.scale(x, Num::int(2));
    let arg = g.sub(two_x, y);
    let s = g.sin(arg);
    let mut lowering = TrigLowering::new(&syms[..2]);
    let l = lowering.lower(&mut g, s);
    for id in g.topo(&[l]) {
        if let dynamics_gen::expr::Node::Call(_, a) = g.node(id) {
            assert!(
                matches!(g.node(*a), dynamics_gen::expr::Node::Sym(_)),
                "{}",
                g.display(id)
            );
        }
    }
    assert_eq!(lowering.names.get(&l).map(String::as_str), Some("s_2x_my"));
}
