//! The generated `points` of every system equal its symbolic drawing evaluated by the
//! interpreter, and the static drawing data match the model's.

use dynamics_api::{Point, System, Vector, Visitor};

fn model(name: &str) -> dynamics_gen::Model {
    let path = format!(
        "{}/systems/descriptions/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    dynamics_gen::model::load(&path, &std::fs::read_to_string(&path).unwrap()).unwrap()
}

struct Check;

impl Visitor for Check {
    type Output = bool;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> bool {
        let name = s.info().name;
        let m = model(name);
        let (Some(d), Some(md)) = (s.drawing(), m.drawing.as_ref()) else {
            assert_eq!(s.drawing().is_some(), m.drawing.is_some(), "{name}");
            let mut out = [Point::origin(); 4];
            assert_eq!(s.points_into(&Vector::<N>::zeros(), 0.0, &mut out), 0);
            return false;
        };
        assert_eq!(d.dim, md.dim, "{name}");
        assert_eq!(d.segments, md.segments.as_slice(), "{name}");
        assert_eq!(d.joints, md.joints.as_slice(), "{name}");
        let names: Vec<&str> = d.points.iter().map(|p| p.name).collect();
        let mnames: Vec<&str> = md.points.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, mnames, "{name}");
        let mut out = vec![Point::origin(); d.points.len()];
        for k in 0..20 {
            let x = |i: usize| ((k * 7 + i * 3) as f64 * 0.7371).sin() * 3.0;
            let q1 = Vector::<N>::from_fn(|i, _| x(i));
            let q2 = x(N);
            assert_eq!(s.points_into(&q1, q2, &mut out), d.points.len());
            let mut v = m.default_values();
            let q: Vec<f64> = q1.iter().copied().chain([q2]).collect();
            m.set_state(&mut v, &q, &vec![0.0; N + 1]);
            for (p, mp) in out.iter().zip(&md.points) {
                for c in 0..3 {
                    let want = mp.pos.get(c).map_or(0.0, |&id| m.graph.eval(id, &v));
                    assert!(
                        (p[c] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                        "{name}: point {} coordinate {c}: {} vs {want}",
                        mp.name,
                        p[c]
                    );
                }
            }
        }
        true
    }
}

#[test]
fn generated_points_equal_the_symbolic_drawing() {
    let drawn: Vec<&str> = systems::NAMES
        .iter()
        .copied()
        .filter(|n| systems::visit(n, Check).unwrap())
        .collect();
    // Every description has point masses or a [drawing] table.
    assert_eq!(drawn, systems::NAMES);
}
