//! Generated dynamics of every system in `descriptions/`, one module each, built by
//! `build.rs` with `dynamics-gen`. Each system implements [`dynamics_api::System`].
//!
//! ```
//! use dynamics_api::{System, Vector};
//!
//! let robot = systems::Tiptoebot::default();
//! let (q1, q1dot) = (Vector::<2>::new(0.1, 0.2), Vector::<2>::zeros());
//! let t = robot.terms(&q1, 0.3, &q1dot, 0.0);
//! // Eq. (9): the accelerations under a knee torque of 0.5 N m.
//! let (q1dd, q2dd) = t.accelerations(&Vector::<2>::new(0.5, 0.0));
//! assert!(q1dd.iter().all(|a| a.is_finite()) && q2dd.is_finite());
//! // Other parameters: the lumped ones and every constant are recomputed once, here.
//! let heavier = systems::Tiptoebot::new(systems::TiptoebotParams { m3: 0.2, ..Default::default() });
//! assert!(heavier.terms(&q1, 0.3, &q1dot, 0.0).m22 > t.m22);
//! ```

// The generated parameter docs write units in brackets (`m1` [kg]), which rustdoc would take
// for links; they are meant as text.
#![allow(rustdoc::broken_intra_doc_links)]

include!(concat!(env!("OUT_DIR"), "/systems.rs"));
