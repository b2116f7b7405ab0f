//! Systems behind a pointer, so that code consuming them is compiled once per number of
//! active coordinates instead of once per system: the command line links a registry of
//! [`AnySystem`]s and never names a system's type (see docs/internals/workspace.md).
//!
//! ```
//! use dynamics_api::{AnySystem, Erased, System, Visitor};
//! # use dynamics_api::{Defaults, Linearization, SystemInfo, Terms, Vector};
//! # #[derive(Clone)]
//! # struct Spring;
//! # static INFO: SystemInfo = SystemInfo { name: "spring", type_name: "Spring", doc: "",
//! #     source: "", active: &["x"], passive: "th", params: &[] };
//! # impl System<1> for Spring {
//! #     fn info(&self) -> &'static SystemInfo { &INFO }
//! #     fn terms(&self, q1: &Vector<1>, q2: f64, _: &Vector<1>, _: f64) -> Terms<1> {
//! #         let m = dynamics_api::Matrix::<1>::identity();
//! #         Terms { m11: m, m12: Vector::zeros(), m22: 1.0, h1: *q1, h2: q2, b: m, a: -*q1,
//! #             potential: 0.0, energy: 0.0 }
//! #     }
//! #     fn potential(&self, _: &Vector<1>, _: f64) -> f64 { 0.0 }
//! #     fn defaults(&self) -> Option<Defaults<1>> { None }
//! #     fn linearize(&self, _: &Vector<1>, _: f64, _: &Vector<1>, _: f64, _: &Vector<1>)
//! #         -> Linearization<1> { Linearization::nan() }
//! # }
//! struct Name;
//! impl Visitor for Name {
//!     type Output = (usize, &'static str);
//!     fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> Self::Output {
//!         // Instantiated for `Erased<N>` alone, whatever system is behind it.
//!         (N, s.info().name)
//!     }
//! }
//! let any = AnySystem::new(Spring).expect("1 active coordinate");
//! assert_eq!(any.visit(Name), (1, "spring"));
//! ```

use crate::{
    Defaults, Dissipation, Drawing, Linearization, Point, System, SystemInfo, Terms, Vector,
    Visitor,
};
use std::any::Any;
use std::sync::Arc;

/// The object-safe face of a [`System`]: every method of the trait, and
/// [`System::with_parameters`] returning a shared pointer. Implemented for every system.
pub trait DynSystem<const N: usize>: System<N> + Send + Sync {
    /// [`System::with_parameters`], erased.
    fn with_parameters_erased(&self, values: &[f64]) -> Option<Erased<N>>;
}

impl<const N: usize, S: System<N> + Send + Sync + 'static> DynSystem<N> for S {
    fn with_parameters_erased(&self, values: &[f64]) -> Option<Erased<N>> {
        self.with_parameters(values).map(Erased::new)
    }
}

/// A system of `N` active coordinates of any type, shared: a [`System`] that forwards every
/// call (one indirect call each; the terms' arithmetic dominates).
#[derive(Clone)]
pub struct Erased<const N: usize>(Arc<dyn DynSystem<N>>);

impl<const N: usize> Erased<N> {
    /// Erases `system`'s type.
    pub fn new<S: System<N> + Send + Sync + 'static>(system: S) -> Self {
        Erased(Arc::new(system))
    }
}

impl<const N: usize> std::fmt::Debug for Erased<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Erased<{N}>({})", self.0.info().type_name)
    }
}

impl<const N: usize> System<N> for Erased<N> {
    fn info(&self) -> &'static SystemInfo {
        self.0.info()
    }

    #[inline]
    fn terms(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N> {
        self.0.terms(q1, q2, q1dot, q2dot)
    }

    #[inline]
    fn terms_x4(
        &self,
        q1: &[Vector<N>; 4],
        q2: &[f64; 4],
        q1dot: &[Vector<N>; 4],
        q2dot: &[f64; 4],
    ) -> [Terms<N>; 4] {
        self.0.terms_x4(q1, q2, q1dot, q2dot)
    }

    #[inline]
    fn potential(&self, q1: &Vector<N>, q2: f64) -> f64 {
        self.0.potential(q1, q2)
    }

    fn defaults(&self) -> Option<Defaults<N>> {
        self.0.defaults()
    }

    fn parameters(&self) -> Vec<f64> {
        self.0.parameters()
    }

    fn with_parameters(&self, values: &[f64]) -> Option<Self> {
        self.0.with_parameters_erased(values)
    }

    fn drawing(&self) -> Option<&'static Drawing> {
        self.0.drawing()
    }

    fn points_into(&self, q1: &Vector<N>, q2: f64, out: &mut [Point]) -> usize {
        self.0.points_into(q1, q2, out)
    }

    fn dissipation(&self) -> Option<Dissipation<N>> {
        self.0.dissipation()
    }

    fn overridden(&self) -> &'static [&'static str] {
        self.0.overridden()
    }

    fn evaluation(&self) -> Option<String> {
        self.0.evaluation()
    }

    #[inline]
    fn linearize(
        &self,
        q1: &Vector<N>,
        q2: f64,
        q1dot: &Vector<N>,
        q2dot: f64,
        u: &Vector<N>,
    ) -> Linearization<N> {
        self.0.linearize(q1, q2, q1dot, q2dot, u)
    }
}

/// Generates [`AnySystem`] and its dispatch for the listed counts.
macro_rules! any_system {
    ($($variant:ident = $n:literal),*) => {
        /// An erased system of any supported number of active coordinates: what a registry of
        /// systems hands the command line.
        #[derive(Clone, Debug)]
        pub enum AnySystem {
            $(
                #[doc = concat!("A system with ", stringify!($n), " active coordinate(s).")]
                $variant(Erased<$n>),
            )*
        }

        impl AnySystem {
            /// Erases `system`; `None` when `N` exceeds [`AnySystem::MAX_ACTIVE`] (or is 0).
            pub fn new<const N: usize, S: System<N> + Send + Sync + 'static>(system: S) -> Option<Self> {
                let erased: Box<dyn Any> = Box::new(Erased::new(system));
                match N {
                    $($n => erased.downcast::<Erased<$n>>().ok().map(|e| AnySystem::$variant(*e)),)*
                    _ => None,
                }
            }

            /// The number of active coordinates.
            pub fn n_active(&self) -> usize {
                match self {
                    $(AnySystem::$variant(_) => $n,)*
                }
            }

            /// Calls `visitor` with the system, as an [`Erased`].
            pub fn visit<V: Visitor>(&self, visitor: V) -> V::Output {
                match self {
                    $(AnySystem::$variant(s) => visitor.visit::<$n, Erased<$n>>(s),)*
                }
            }
        }
    };
}

any_system!(
    N1 = 1,
    N2 = 2,
    N3 = 3,
    N4 = 4,
    N5 = 5,
    N6 = 6,
    N7 = 7,
    N8 = 8
);

impl AnySystem {
    /// Most active coordinates an erased system may have (each count is one more copy of the
    /// consuming code).
    pub const MAX_ACTIVE: usize = 8;

    /// The static facts of the system behind.
    pub fn info(&self) -> &'static SystemInfo {
        struct Info;
        impl Visitor for Info {
            type Output = &'static SystemInfo;
            fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
                self,
                s: &S,
            ) -> &'static SystemInfo {
                s.info()
            }
        }
        self.visit(Info)
    }
}

/// The systems a program links, by command-line name: what a `systems`-like crate generates
/// and the command line takes.
#[derive(Clone, Copy)]
pub struct Registry {
    /// Command-line names, in order.
    pub names: &'static [&'static str],
    /// The default-parameter system of a name; `None` for an unknown name or one with more
    /// than [`AnySystem::MAX_ACTIVE`] active coordinates.
    pub get: fn(&str) -> Option<AnySystem>,
}
