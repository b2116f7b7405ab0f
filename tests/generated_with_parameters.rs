//! `System::parameters` and `System::with_parameters` on the generated code: the same as
//! building the parameter struct by hand (what a sweep's plant-model mismatch relies on).

use dynamics_api::{System, Vector};
use systems::{Tiptoebot, TiptoebotParams};

#[test]
fn with_parameters_rebuilds_the_system_in_the_declared_order() {
    let s = Tiptoebot::default();
    let names: Vec<&str> = s.info().params.iter().map(|p| p.name).collect();
    let mut p = s.parameters();
    assert_eq!(p.len(), names.len());
    let i = names.iter().position(|n| *n == "m3").unwrap();
    p[i] *= 1.1;
    let heavier = s.with_parameters(&p).unwrap();
    let by_hand = Tiptoebot::new(TiptoebotParams {
        m3: TiptoebotParams::default().m3 * 1.1,
        ..Default::default()
    });
    assert_eq!(heavier, by_hand);
    assert_eq!(heavier.parameters(), p);
    let q1 = Vector::<2>::new(0.2, -0.4);
    assert_eq!(
        heavier.terms(&q1, 0.3, &q1, 1.0),
        by_hand.terms(&q1, 0.3, &q1, 1.0)
    );
    assert!(s.with_parameters(&p[1..]).is_none(), "wrong count");
}
