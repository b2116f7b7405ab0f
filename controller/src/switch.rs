//! Catching at the top: a linear law about the upright equilibrium (LQR from the
//! linearization of (9a)-(9b), or given gains such as the paper's `tau_s`) and the switching
//! rule of Sect. 5.4.

use crate::levelset::LevelSet;
use crate::lqr;
use crate::state::{wrap_angle, State};
use crate::Error;
use dynamics_api::{System, Terms, Vector};
use nalgebra::{DMatrix, DVector};

/// The rule of Sect. 5.4: switch when `V <= v_max` and `|q2 - upright| <= angle_tol`, the
/// angle error wrapped into `(-pi, pi]` (so `-3 pi/2` and `pi/2` are the same upright).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchRule {
    /// Largest `V` at the switch (0.05 in the paper).
    pub v_max: f64,
    /// Largest wrapped passive-angle error at the switch (0.05 in the paper).
    pub angle_tol: f64,
    /// The upright passive angle.
    pub upright_q2: f64,
}

impl SwitchRule {
    /// The paper's rule about `upright_q2`.
    pub fn paper(upright_q2: f64) -> Self {
        Self {
            v_max: 0.05,
            angle_tol: 0.05,
            upright_q2,
        }
    }

    /// A function that is `>= 0` exactly when the rule holds (continuous in the state).
    pub fn margin<const N: usize>(&self, v: f64, x: &State<N>) -> f64 {
        -(v - self.v_max).max(wrap_angle(x.q2 - self.upright_q2).abs() - self.angle_tol)
    }

    /// True when the rule holds.
    pub fn holds<const N: usize>(&self, v: f64, x: &State<N>) -> bool {
        self.margin(v, x) >= 0.0
    }
}

/// `u = u_eq - K (x - x_eq)`, the passive-angle error wrapped.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLaw<const N: usize> {
    /// Gain, `N x (2N + 2)`, columns in the order of (18).
    pub k: DMatrix<f64>,
    /// Equilibrium state.
    pub x_eq: State<N>,
    /// Equilibrium input (gravity torque at the upright).
    pub u_eq: Vector<N>,
}

/// The linearization `xdot = A x + B u` of (19) about a state and input, from the system's
/// Jacobians of (9a)-(9b), in the order of (18).
pub fn linear_model<const N: usize, S: System<N>>(
    system: &S,
    x: &State<N>,
    u: &Vector<N>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let l = system.linearize(&x.q1, x.q2, &x.q1dot, x.q2dot, u);
    let n = 2 * N + 2;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, N);
    for i in 0..=N {
        a[(i, N + 1 + i)] = 1.0;
    }
    for i in 0..N {
        let r = N + 1 + i;
        for j in 0..N {
            a[(r, j)] = l.dq1dd_dq1[(i, j)];
            a[(r, N + 1 + j)] = l.dq1dd_dq1dot[(i, j)];
            b[(r, j)] = l.dq1dd_du[(i, j)];
        }
        a[(r, N)] = l.dq1dd_dq2[i];
        a[(r, 2 * N + 1)] = l.dq1dd_dq2dot[i];
    }
    let r = 2 * N + 1;
    for j in 0..N {
        a[(r, j)] = l.dq2dd_dq1[j];
        a[(r, N + 1 + j)] = l.dq2dd_dq1dot[j];
        b[(r, j)] = l.dq2dd_du[j];
    }
    a[(r, N)] = l.dq2dd_dq2;
    a[(r, 2 * N + 1)] = l.dq2dd_dq2dot;
    (a, b)
}

/// Input that holds the system at rest at `x` (the gravity torque `h1(q, 0)`).
pub fn holding_input<const N: usize, S: System<N>>(system: &S, x: &State<N>) -> Vector<N> {
    system.terms(&x.q1, x.q2, &Vector::zeros(), 0.0).h1
}

impl<const N: usize> LinearLaw<N> {
    /// LQR about the upright `(q1, q2)` at rest with weights `Q`, `R`.
    pub fn lqr<S: System<N>>(
        system: &S,
        upright_q1: Vector<N>,
        upright_q2: f64,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<Self, Error> {
        let x_eq = State::new(upright_q1, upright_q2, Vector::zeros(), 0.0);
        let u_eq = holding_input(system, &x_eq);
        let (a, b) = linear_model(system, &x_eq, &u_eq);
        let (k, _) = lqr::lqr(&a, &b, q, r)?;
        Ok(Self { k, x_eq, u_eq })
    }

    /// A given gain row-major `N x (2N + 2)` about the upright at rest.
    pub fn from_gain<S: System<N>>(
        system: &S,
        upright_q1: Vector<N>,
        upright_q2: f64,
        k: DMatrix<f64>,
    ) -> Result<Self, Error> {
        if k.nrows() != N || k.ncols() != 2 * N + 2 || k.iter().any(|v| !v.is_finite()) {
            return Err(Error::Linear(format!(
                "linear gain must be finite and {N} x {}, got {} x {}",
                2 * N + 2,
                k.nrows(),
                k.ncols()
            )));
        }
        let x_eq = State::new(upright_q1, upright_q2, Vector::zeros(), 0.0);
        let u_eq = holding_input(system, &x_eq);
        Ok(Self { k, x_eq, u_eq })
    }

    /// The state error, passive angle wrapped.
    pub fn error(&self, x: &State<N>) -> DVector<f64> {
        let mut d = x.add_scaled(-1.0, &self.x_eq);
        d.q2 = wrap_angle(d.q2);
        DVector::from_vec(d.to_vec())
    }

    /// The input at `x` (without allocating: it runs at every step once caught).
    pub fn input(&self, x: &State<N>) -> Vector<N> {
        let mut d = x.add_scaled(-1.0, &self.x_eq);
        d.q2 = wrap_angle(d.q2);
        let once = std::iter::once;
        let e = (d.q1.iter().copied())
            .chain(once(d.q2))
            .chain(d.q1dot.iter().copied())
            .chain(once(d.q2dot));
        let mut du = Vector::<N>::zeros();
        for (j, ej) in e.enumerate() {
            for i in 0..N {
                du[i] += self.k[(i, j)] * ej;
            }
        }
        self.u_eq - du
    }

    /// Closed-loop poles `eig(A - B K)` of the linearization about the equilibrium.
    pub fn closed_loop_poles<S: System<N>>(&self, system: &S) -> Vec<(f64, f64)> {
        let (a, b) = linear_model(system, &self.x_eq, &self.u_eq);
        let acl = a - b * &self.k;
        let mut p: Vec<(f64, f64)> = acl
            .complex_eigenvalues()
            .iter()
            .map(|c| (c.re, c.im))
            .collect();
        p.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        p
    }
}

/// `V` at a state.
pub fn v_at<const N: usize, S: System<N>>(
    system: &S,
    ls: &LevelSet<N>,
    x: &State<N>,
) -> (Terms<N>, f64) {
    let t = x.terms(system);
    let v = ls.v(&t, x);
    (t, v)
}
