//! Every generated system checked against its definitions and against physics, at random
//! states: finite-difference Euler-Lagrange terms, B S = I, A and E by definition, the
//! symbolic model evaluated directly, M symmetric positive definite, Mdot - 2C skew,
//! energy conservation under u = 0, Lemma 1's energy jump, and the Jacobians.

use dynamics_api::{Matrix, System, Terms, Vector, Visitor};
use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const STATES: usize = 50;

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_close(what: &str, sys: &str, a: f64, b: f64, tol: f64) {
    assert!(
        rel_close(a, b, tol),
        "{sys}: {what}: {a} vs {b} (tol {tol})"
    );
}

struct State<const N: usize> {
    q1: Vector<N>,
    q2: f64,
    q1dot: Vector<N>,
    q2dot: f64,
}

fn random_state<const N: usize>(rng: &mut SmallRng) -> State<N> {
    State {
        q1: Vector::<N>::from_fn(|_, _| rng.gen_range(-3.2..3.2)),
        q2: rng.gen_range(-4.7..1.6),
        q1dot: Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
        q2dot: rng.gen_range(-2.0..2.0),
    }
}

/// Full mass matrix, coordinates `[q1.., q2]`.
fn full_m<const N: usize>(t: &Terms<N>) -> DMatrix<f64> {
    let n = N + 1;
    DMatrix::from_fn(n, n, |i, j| match (i < N, j < N) {
        (true, true) => t.m11[(i, j)],
        (true, false) => t.m12[i],
        (false, true) => t.m12[j],
        (false, false) => t.m22,
    })
}

fn split<const N: usize>(q: &DVector<f64>) -> (Vector<N>, f64) {
    (Vector::<N>::from_fn(|i, _| q[i]), q[N])
}

fn m_at<const N: usize, S: System<N>>(s: &S, q: &DVector<f64>) -> DMatrix<f64> {
    let (q1, q2) = split::<N>(q);
    full_m(&s.terms(&q1, q2, &Vector::<N>::zeros(), 0.0))
}

fn f_at<const N: usize, S: System<N>>(s: &S, q: &DVector<f64>) -> f64 {
    let (q1, q2) = split::<N>(q);
    s.potential(&q1, q2)
}

/// dM/dq_k by central differences.
fn dm<const N: usize, S: System<N>>(s: &S, q: &DVector<f64>, k: usize) -> DMatrix<f64> {
    let eps = 1e-6;
    let mut p = q.clone();
    p[k] += eps;
    let mut m = q.clone();
    m[k] -= eps;
    (m_at::<N, S>(s, &p) - m_at::<N, S>(s, &m)) / (2.0 * eps)
}

struct Check;

impl Visitor for Check {
    type Output = ();

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) {
        let name = s.info().name;
        let path = format!(
            "{}/systems/descriptions/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap();
        let model = dynamics_gen::model::load(&path, &text).unwrap();
        let mut rng = SmallRng::seed_from_u64(7);
        let n = N + 1;
        for _ in 0..STATES {
            let st = random_state::<N>(&mut rng);
            let t = s.terms(&st.q1, st.q2, &st.q1dot, st.q2dot);
            assert!(t.is_finite(), "{name}: non-finite terms");
            let q = DVector::from_iterator(n, st.q1.iter().copied().chain([st.q2]));
            let qd = DVector::from_iterator(n, st.q1dot.iter().copied().chain([st.q2dot]));
            let m = full_m(&t);

            // M symmetric positive definite.
            assert!(
                m.clone().cholesky().is_some(),
                "{name}: M not positive definite"
            );

            // h from M and F alone, by central differences of the generated M and F.
            let dms: Vec<DMatrix<f64>> = (0..n).map(|k| dm::<N, S>(s, &q, k)).collect();
            let mut h_fd = DVector::zeros(n);
            let mut c = DMatrix::zeros(n, n);
            for i in 0..n {
                let mut gi = q.clone();
                gi[i] += 1e-6;
                let mut gm = q.clone();
                gm[i] -= 1e-6;
                let df = (f_at::<N, S>(s, &gi) - f_at::<N, S>(s, &gm)) / 2e-6;
                for j in 0..n {
                    for k in 0..n {
                        let gamma = 0.5 * (dms[k][(i, j)] + dms[j][(i, k)] - dms[i][(j, k)]);
                        c[(i, j)] += gamma * qd[k];
                    }
                }
                h_fd[i] = (c.row(i) * &qd)[0] + df;
            }
            let h: Vec<f64> = t.h1.iter().copied().chain([t.h2]).collect();
            for i in 0..n {
                assert_close(
                    &format!("h[{i}] vs finite differences"),
                    name,
                    h[i],
                    h_fd[i],
                    1e-6,
                );
            }

            // Mdot - 2C skew-symmetric.
            let mdot: DMatrix<f64> =
                (0..n).fold(DMatrix::zeros(n, n), |acc, k| acc + &dms[k] * qd[k]);
            let skew = &mdot - 2.0 * &c;
            let sym = &skew + skew.transpose();
            assert!(
                sym.amax() <= 1e-6 * (1.0 + mdot.amax()),
                "{name}: Mdot - 2C not skew: {}",
                sym.amax()
            );

            // B S = I, A and E by definition.
            let schur: Matrix<N> = t.m11 - t.m12 * t.m12.transpose() / t.m22;
            let bs = t.b * schur;
            assert!(
                (bs - Matrix::<N>::identity()).amax() < 1e-9,
                "{name}: B S != I"
            );
            let a = t.b * (t.m12 * t.h2 - t.h1 * t.m22) / t.m22;
            for i in 0..N {
                assert_close("A", name, t.a[i], a[i], 1e-10);
            }
            let e = 0.5 * (qd.transpose() * &m * &qd)[0] + t.potential;
            assert_close("E", name, t.energy, e, 1e-12);

            // Generated code equals the symbolic model evaluated directly.
            let q1: Vec<f64> = st.q1.iter().copied().collect();
            let q1d: Vec<f64> = st.q1dot.iter().copied().collect();
            let ev = model.evaluate(&q1, st.q2, &q1d, st.q2dot).unwrap();
            for i in 0..N {
                for j in 0..N {
                    assert_close("M11 vs model", name, t.m11[(i, j)], ev.m11[i][j], 1e-12);
                    assert_close("B vs model", name, t.b[(i, j)], ev.b[i][j], 1e-9);
                }
                assert_close("M12 vs model", name, t.m12[i], ev.m12[i], 1e-12);
                assert_close("h1 vs model", name, t.h1[i], ev.h1[i], 1e-11);
                assert_close("A vs model", name, t.a[i], ev.a[i], 1e-9);
            }
            assert_close("M22 vs model", name, t.m22, ev.m22, 1e-12);
            assert_close("h2 vs model", name, t.h2, ev.h2, 1e-11);
            assert_close("F vs model", name, t.potential, ev.f, 1e-12);
            assert_close("E vs model", name, t.energy, ev.e, 1e-12);

            // Lemma 1: braking along the impulse line (12) changes E by -1/2 q1dot' B^-1 q1dot.
            let q2dot_plus = st.q2dot + t.m12.dot(&st.q1dot) / t.m22;
            let after = s.terms(&st.q1, st.q2, &Vector::<N>::zeros(), q2dot_plus);
            let binv = t.b.try_inverse().unwrap();
            let de = -0.5 * (st.q1dot.transpose() * binv * st.q1dot)[0];
            assert_close(
                "Lemma 1 energy jump",
                name,
                after.energy - t.energy,
                de,
                1e-10,
            );

            // Jacobians of the accelerations against central differences.
            let u = Vector::<N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            let lin = s.linearize(&st.q1, st.q2, &st.q1dot, st.q2dot, &u);
            assert!(lin.is_finite(), "{name}: non-finite linearization");
            let acc = |q1: &Vector<N>, q2: f64, q1d: &Vector<N>, q2d: f64, u: &Vector<N>| {
                s.terms(q1, q2, q1d, q2d).accelerations(u)
            };
            let (a1, a2) = acc(&st.q1, st.q2, &st.q1dot, st.q2dot, &u);
            assert!(
                (a1 - lin.q1dd).amax() < 1e-9 * (1.0 + a1.amax()),
                "{name}: qdd"
            );
            assert_close("q2dd", name, a2, lin.q2dd, 1e-9);
            // Perturb one state or input variable: (q1, q2, q1dot, q2dot, u) as one vector.
            let point = DVector::from_iterator(
                3 * N + 2,
                st.q1
                    .iter()
                    .copied()
                    .chain([st.q2])
                    .chain(st.q1dot.iter().copied())
                    .chain([st.q2dot])
                    .chain(u.iter().copied()),
            );
            let acc_at = |x: &DVector<f64>| {
                let q1 = Vector::<N>::from_fn(|i, _| x[i]);
                let q1d = Vector::<N>::from_fn(|i, _| x[N + 1 + i]);
                let u = Vector::<N>::from_fn(|i, _| x[2 * N + 2 + i]);
                acc(&q1, x[N], &q1d, x[2 * N + 1], &u)
            };
            // Analytic column for variable `v`: (d q1dd / dv, d q2dd / dv).
            let column = |v: usize| -> (Vector<N>, f64) {
                match v {
                    v if v < N => (lin.dq1dd_dq1.column(v).into_owned(), lin.dq2dd_dq1[v]),
                    v if v == N => (lin.dq1dd_dq2, lin.dq2dd_dq2),
                    v if v < 2 * N + 1 => (
                        lin.dq1dd_dq1dot.column(v - N - 1).into_owned(),
                        lin.dq2dd_dq1dot[v - N - 1],
                    ),
                    v if v == 2 * N + 1 => (lin.dq1dd_dq2dot, lin.dq2dd_dq2dot),
                    v => (
                        lin.dq1dd_du.column(v - 2 * N - 2).into_owned(),
                        lin.dq2dd_du[v - 2 * N - 2],
                    ),
                }
            };
            let eps = 1e-6;
            for v in 0..3 * N + 2 {
                let mut p = point.clone();
                p[v] += eps;
                let mut m = point.clone();
                m[v] -= eps;
                let ((p1, p2), (m1, m2)) = (acc_at(&p), acc_at(&m));
                let (c1, c2) = column(v);
                for i in 0..N {
                    assert_close(
                        &format!("d q1dd[{i}] / d x[{v}]"),
                        name,
                        c1[i],
                        (p1[i] - m1[i]) / (2.0 * eps),
                        1e-5,
                    );
                }
                assert_close(
                    &format!("d q2dd / d x[{v}]"),
                    name,
                    c2,
                    (p2 - m2) / (2.0 * eps),
                    1e-5,
                );
            }
        }
    }
}

#[test]
fn every_generated_system_matches_its_definitions_and_physics() {
    assert!(systems::NAMES.len() >= 9);
    for name in systems::NAMES {
        systems::visit(name, Check).unwrap();
    }
}

/// Fixed-step RK4 with u = 0; returns the largest relative energy error.
struct Conservation {
    dt: f64,
    t_end: f64,
}

impl Visitor for Conservation {
    type Output = f64;

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> f64 {
        let u = Vector::<N>::zeros();
        let f = |x: &(Vector<N>, f64, Vector<N>, f64)| {
            let t = s.terms(&x.0, x.1, &x.2, x.3);
            let (a1, a2) = t.accelerations(&u);
            (x.2, x.3, a1, a2)
        };
        let add =
            |x: &(Vector<N>, f64, Vector<N>, f64), k: &(Vector<N>, f64, Vector<N>, f64), h: f64| {
                (x.0 + k.0 * h, x.1 + k.1 * h, x.2 + k.2 * h, x.3 + k.3 * h)
            };
        let mut rng = SmallRng::seed_from_u64(11);
        let st = random_state::<N>(&mut rng);
        let mut x = (st.q1, st.q2, st.q1dot * 0.5, st.q2dot * 0.5);
        let energy = |x: &(Vector<N>, f64, Vector<N>, f64)| s.terms(&x.0, x.1, &x.2, x.3).energy;
        let e0 = energy(&x);
        let scale = e0
            .abs()
            .max(s.terms(&x.0, x.1, &x.2, x.3).potential.abs())
            .max(1e-3);
        let steps = (self.t_end / self.dt).round() as usize;
        let mut worst: f64 = 0.0;
        for _ in 0..steps {
            let h = self.dt;
            let k1 = f(&x);
            let k2 = f(&add(&x, &k1, h / 2.0));
            let k3 = f(&add(&x, &k2, h / 2.0));
            let k4 = f(&add(&x, &k3, h));
            x = (
                x.0 + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (h / 6.0),
                x.1 + (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) * (h / 6.0),
                x.2 + (k1.2 + k2.2 * 2.0 + k3.2 * 2.0 + k4.2) * (h / 6.0),
                x.3 + (k1.3 + 2.0 * k2.3 + 2.0 * k3.3 + k4.3) * (h / 6.0),
            );
            worst = worst.max((energy(&x) - e0).abs() / scale);
        }
        worst
    }
}

#[test]
fn energy_is_conserved_without_input() {
    for name in systems::NAMES {
        let dt = if name.starts_with("chain") {
            2.5e-5
        } else {
            1e-4
        };
        let err = systems::visit(name, Conservation { dt, t_end: 10.0 }).unwrap();
        assert!(
            err < 1e-9,
            "{name}: relative energy drift {err:e} over 10 s with dt = {dt}"
        );
    }
}

/// `terms_x4` (the generated code over SIMD lanes) against `terms` at each of its four
/// states, bit for bit, at random states and with one lane past the trigonometric reduction's
/// bound (where that lane, and so all four, take the scalar path).
struct LanesMatchScalar;

impl Visitor for LanesMatchScalar {
    type Output = ();

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) {
        let name = s.info().name;
        let bits = |t: &Terms<N>| -> Vec<u64> {
            let mut v: Vec<f64> = Vec::new();
            v.extend(t.m11.iter());
            v.extend(t.m12.iter());
            v.push(t.m22);
            v.extend(t.h1.iter());
            v.push(t.h2);
            v.extend(t.b.iter());
            v.extend(t.a.iter());
            v.push(t.potential);
            v.push(t.energy);
            v.into_iter().map(f64::to_bits).collect()
        };
        let mut rng = SmallRng::seed_from_u64(13);
        for round in 0..64 {
            let mut st: Vec<State<N>> = (0..4).map(|_| random_state::<N>(&mut rng)).collect();
            if round == 0 {
                st[2].q2 = 3.0e5;
                st[1].q1[0] = -1.0e6;
            }
            let q1 = core::array::from_fn(|l| st[l].q1);
            let q2 = core::array::from_fn(|l| st[l].q2);
            let q1dot = core::array::from_fn(|l| st[l].q1dot);
            let q2dot = core::array::from_fn(|l| st[l].q2dot);
            let lanes = s.terms_x4(&q1, &q2, &q1dot, &q2dot);
            for (l, x) in st.iter().enumerate() {
                let one = s.terms(&x.q1, x.q2, &x.q1dot, x.q2dot);
                assert_eq!(
                    bits(&lanes[l]),
                    bits(&one),
                    "{name}: lane {l}, round {round}"
                );
            }
        }
    }
}

#[test]
fn terms_x4_equals_terms_bit_for_bit() {
    for name in systems::NAMES {
        systems::visit(name, LanesMatchScalar).unwrap();
    }
}
