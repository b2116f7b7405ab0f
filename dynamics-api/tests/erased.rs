//! The erased system behaves as the system behind it: the same terms, linearization and
//! parameters, `with_parameters` rebuilt through the pointer, and the dispatch by count.

use dynamics_api::{
    AnySystem, Defaults, Erased, Linearization, Matrix, ParamInfo, System, SystemInfo, Terms,
    Vector, Visitor,
};

/// A pendulum on a cart-like active coordinate (N copies of it, uncoupled), with a length
/// parameter: enough state dependence to tell evaluations apart.
#[derive(Clone, Debug, PartialEq)]
struct Pendulum<const N: usize> {
    l: f64,
}

static PARAMS: [ParamInfo; 1] = [ParamInfo {
    name: "l",
    default: 1.0,
    unit: "m",
}];

static INFO: SystemInfo = SystemInfo {
    name: "pendulum",
    type_name: "Pendulum",
    doc: "test",
    source: "test",
    active: &["x"],
    passive: "th",
    params: &PARAMS,
};

impl<const N: usize> System<N> for Pendulum<N> {
    fn info(&self) -> &'static SystemInfo {
        &INFO
    }

    fn terms(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N> {
        let m11 = Matrix::<N>::identity() * (2.0 + q2.cos());
        let m12 = Vector::<N>::from_element(self.l * q2.cos());
        let m22 = self.l * self.l;
        let h1 = q1dot * q2dot;
        let h2 = 9.81 * self.l * q2.sin() + q1.sum();
        let schur = m11 - m12 * m12.transpose() / m22;
        let b = schur
            .try_inverse()
            .unwrap_or(Matrix::<N>::from_element(f64::NAN));
        let a = b * (m12 * h2 / m22 - h1);
        Terms {
            m11,
            m12,
            m22,
            h1,
            h2,
            b,
            a,
            potential: self.potential(q1, q2),
            energy: 0.0,
        }
    }

    fn potential(&self, _: &Vector<N>, q2: f64) -> f64 {
        -9.81 * self.l * q2.cos()
    }

    fn defaults(&self) -> Option<Defaults<N>> {
        Some(Defaults::upright(9.81 * self.l, Vector::zeros(), 0.0))
    }

    fn parameters(&self) -> Vec<f64> {
        vec![self.l]
    }

    fn with_parameters(&self, values: &[f64]) -> Option<Self> {
        match values {
            [l] => Some(Pendulum { l: *l }),
            _ => None,
        }
    }

    fn linearize(
        &self,
        _: &Vector<N>,
        q2: f64,
        _: &Vector<N>,
        _: f64,
        _: &Vector<N>,
    ) -> Linearization<N> {
        let mut l = Linearization::nan();
        l.q2dd = q2 * self.l;
        l
    }
}

#[test]
fn the_erased_system_answers_as_the_system_behind_it() {
    let p = Pendulum::<2> { l: 0.7 };
    let e = Erased::new(p.clone());
    let (q1, q1dot) = (Vector::<2>::new(0.1, -0.4), Vector::<2>::new(1.5, 0.2));
    assert_eq!(
        e.terms(&q1, 0.3, &q1dot, -2.0),
        p.terms(&q1, 0.3, &q1dot, -2.0)
    );
    assert_eq!(e.potential(&q1, 0.3), p.potential(&q1, 0.3));
    assert_eq!(e.defaults(), p.defaults());
    assert_eq!(e.parameters(), vec![0.7]);
    assert_eq!(e.info().name, "pendulum");
    let u = Vector::<2>::zeros();
    assert_eq!(
        e.linearize(&q1, 0.3, &q1dot, 0.0, &u).q2dd,
        p.linearize(&q1, 0.3, &q1dot, 0.0, &u).q2dd
    );
    // Rebuilt through the pointer: the other length changes the terms as the concrete one's.
    let heavier = e.with_parameters(&[1.3]).expect("one parameter");
    assert_eq!(heavier.parameters(), vec![1.3]);
    assert_eq!(
        heavier.terms(&q1, 0.3, &q1dot, -2.0),
        Pendulum::<2> { l: 1.3 }.terms(&q1, 0.3, &q1dot, -2.0)
    );
    assert_ne!(
        heavier.terms(&q1, 0.3, &q1dot, -2.0),
        e.terms(&q1, 0.3, &q1dot, -2.0)
    );
    assert!(e.with_parameters(&[1.0, 2.0]).is_none());
}

struct Count;

impl Visitor for Count {
    type Output = (usize, String);
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        _: &S,
    ) -> (usize, String) {
        (N, std::any::type_name::<S>().to_string())
    }
}

#[test]
fn any_system_dispatches_on_the_count_with_one_type_per_count() {
    for (any, n) in [
        (AnySystem::new(Pendulum::<1> { l: 1.0 }), 1),
        (AnySystem::new(Pendulum::<3> { l: 1.0 }), 3),
        (AnySystem::new(Pendulum::<8> { l: 1.0 }), 8),
    ] {
        let any = any.expect("a supported count");
        assert_eq!(any.n_active(), n);
        assert_eq!(any.info().name, "pendulum");
        let (seen, ty) = any.visit(Count);
        assert_eq!(seen, n);
        assert!(ty.contains("Erased<"), "{ty}");
    }
    assert_eq!(AnySystem::MAX_ACTIVE, 8);
    assert!(AnySystem::new(Pendulum::<9> { l: 1.0 }).is_none());
}
