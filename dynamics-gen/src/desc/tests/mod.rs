//! The description parser: valid files, and one located error per kind of mistake (the
//! submodules, one per kind).

use super::*;

mod bodies;
mod missing;
mod names;
mod rig;
mod sizes;
mod syntax;
mod values;

const ROTARY: &str = include_str!("../../../../systems/descriptions/rotary-pendulum.toml");
const TIPTOE: &str = include_str!("../../../../systems/descriptions/tiptoebot.toml");

/// A small valid description; the error tests change one line of it.
const BASE: &str = r#"[system]
name = "Cart"
doc = "A test system."
source = "tests"

[coordinates]
active = ["x", "y"]
passive = "th"

[parameters]
m = { value = 1, unit = "kg" }
l = { value = 0.5, unit = "m" }
g = { value = 9.8, unit = "m/s^2" }

[lumped]
a = "m * l"
b = "a * g"

[mass_matrix]
M11 = [["m + a", "0"], ["m"]]
M12 = ["a * cos(th)", "0"]
M22 = "a * l"

[potential]
F = "b * sin(th)"

[control]
energy_target = "b"
upright = [0, 0, 1.5]
initial_state = [0, 0, 0, 0, 0, 0]
kp = [1, 2]
kd = [1, 2]
kc = [1, 2]
ke = 3
"#;

/// BASE with its inertia given by two planar point masses instead.
fn point_mass_base() -> String {
    BASE.replace(
        "[mass_matrix]\nM11 = [[\"m + a\", \"0\"], [\"m\"]]\nM12 = [\"a * cos(th)\", \"0\"]\nM22 = \"a * l\"\n",
        "[[point_mass]]\nmass = \"m\"\nposition = [\"x\", \"y\"]\n\n[[point_mass]]\nmass = \"m\"\nposition = [\"x + l * cos(th)\", \"y + l * sin(th)\"]\n",
    )
}

fn replaced(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "`{from}` not in the base description");
    base.replacen(from, to, 1)
}

fn err_in(base: &str, from: &str, to: &str) -> DescError {
    let text = replaced(base, from, to);
    match parse("test.toml", &text) {
        Ok(_) => panic!("expected an error after replacing `{from}` with `{to}`"),
        Err(e) => e,
    }
}

fn err(from: &str, to: &str) -> DescError {
    err_in(BASE, from, to)
}

#[track_caller]
fn expect(e: &DescError, kind: ErrorKind, line: usize, column: usize, snippet: &str, msg: &str) {
    assert_eq!(e.kind, kind, "{e}");
    assert_eq!((e.line, e.column), (line, column), "{e}");
    assert_eq!(e.snippet, snippet, "{e}");
    assert!(e.message.contains(msg), "message lacks `{msg}`: {e}");
    assert!(!e.hint.is_empty(), "{e}");
    assert!(!e.hint.contains('\n'), "{e}");
}

/// The expression as an s-expression, for precedence tests.
fn sexp(ast: &Ast) -> String {
    match ast {
        Ast::Num { text, .. } => text.clone(),
        Ast::Ident { name, .. } => name.clone(),
        Ast::Neg { arg, .. } => format!("(neg {})", sexp(arg)),
        Ast::Binary { op, lhs, rhs, .. } => {
            let op = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
                BinOp::Div => "/",
                BinOp::Pow => "^",
            };
            format!("({op} {} {})", sexp(lhs), sexp(rhs))
        }
        Ast::Call { func, arg, .. } => format!("({} {})", func.name(), sexp(arg)),
    }
}

fn expr(src: &str) -> String {
    sexp(&parse_expr("e", src, 0, src).unwrap())
}

fn expr_err(src: &str) -> DescError {
    parse_expr("e", src, 0, src).unwrap_err()
}

fn names(v: &[Spanned<String>]) -> Vec<&str> {
    v.iter().map(|s| s.value.as_str()).collect()
}

fn at<'a>(d: &'a Description, s: &Spanned<String>) -> &'a str {
    &d.text[s.span.start..s.span.end]
}

// ---- valid files ----

#[test]
fn parses_rotary_pendulum() {
    let d = parse("rotary-pendulum.toml", ROTARY).unwrap();
    assert_eq!(d.name.value, "RotaryPendulum");
    assert_eq!(at(&d, &d.name), "RotaryPendulum");
    assert_eq!(names(&d.active), ["phi"]);
    assert_eq!(d.passive.value, "theta");
    let params: Vec<_> = d
        .params
        .iter()
        .map(|p| (p.name.value.as_str(), p.value.value))
        .collect();
    assert_eq!(
        params,
        [
            ("gamma1", 0.012),
            ("gamma2", 0.0042),
            ("gamma3", -0.0038),
            ("gamma4", 0.119)
        ]
    );
    assert_eq!(d.params[3].unit.value, "N m");
    assert!(d.lumped.is_empty());
    let Inertia::Blocks {
        m11,
        m11_full,
        m12,
        m22,
        ..
    } = &d.inertia
    else {
        panic!("expected mass-matrix blocks");
    };
    assert!(!m11_full);
    assert_eq!(sexp(&m11[0][0]), "(+ gamma1 (* gamma2 (^ (cos theta) 2)))");
    assert_eq!(
        &ROTARY[m11[0][0].span().start..m11[0][0].span().end],
        "gamma1 + gamma2 * cos(theta)^2"
    );
    assert_eq!(sexp(&m12[0]), "(* gamma3 (sin theta))");
    assert_eq!(sexp(m22), "gamma2");
    assert_eq!(
        sexp(d.potential.f.as_ref().unwrap()),
        "(* gamma4 (sin theta))"
    );
    let c = d.control.unwrap();
    assert_eq!(sexp(c.energy_target.as_ref().unwrap()), "gamma4");
    assert_eq!(c.upright.value, [0.0, std::f64::consts::FRAC_PI_2]);
    assert_eq!(c.initial_state.unwrap().value, [0.01, -1.42, 0.05, 0.0]);
    let g = c.gains.unwrap();
    assert_eq!(
        (g.kp.value[0], g.kd.value[0], g.kc.value[0], g.ke.value),
        (0.5, 0.3, 0.08, 100.0)
    );
}

#[test]
fn parses_tiptoebot() {
    let d = parse("tiptoebot.toml", TIPTOE).unwrap();
    assert_eq!(d.name.value, "Tiptoebot");
    assert_eq!(names(&d.active), ["th2", "th3"]);
    assert_eq!(d.passive.value, "th1");
    let params: Vec<_> = d.params.iter().map(|p| p.name.value.as_str()).collect();
    assert_eq!(params, ["m1", "m2", "m3", "l1", "l2", "l3", "g"]);
    let lumped: Vec<_> = d.lumped.iter().map(|l| l.name.value.as_str()).collect();
    assert_eq!(
        lumped,
        ["a1", "a2", "a3", "a4", "a5", "a6", "beta1", "beta2", "beta3"]
    );
    assert_eq!(sexp(&d.lumped[0].expr), "(* (+ (+ m1 m2) m3) (^ l1 2))");
    let Inertia::Bodies {
        point_masses: pms, ..
    } = &d.inertia
    else {
        panic!("expected point masses");
    };
    assert_eq!(pms.len(), 3);
    assert!(pms.iter().all(|p| p.position.len() == 2));
    assert_eq!(sexp(&pms[0].position[1]), "(* l1 (sin th1))");
    assert!(TIPTOE[pms[2].span.start..].starts_with("[[point_mass]]\nmass = \"m3\""));
    let c = d.control.unwrap();
    assert_eq!(c.gains.as_ref().unwrap().kp.value, [70.0, 70.0]);
    assert_eq!(c.initial_state.unwrap().value.len(), 6);
    assert_eq!(c.gains.unwrap().ke.value, 2.2);
}

#[test]
fn parses_base_with_integers_as_floats() {
    let d = parse("test.toml", BASE).unwrap();
    assert_eq!(d.params[0].value.value, 1.0);
    assert_eq!(
        &BASE[d.params[0].value.span.start..d.params[0].value.span.end],
        "1"
    );
    let c = d.control.unwrap();
    assert_eq!(c.gains.unwrap().ke.value, 3.0);
    assert_eq!(c.upright.value, [0.0, 0.0, 1.5]);
}

#[test]
fn accepts_full_m11() {
    let text = replaced(
        BASE,
        "[[\"m + a\", \"0\"], [\"m\"]]",
        "[[\"m + a\", \"0\"], [\"0\", \"m\"]]",
    );
    let d = parse("test.toml", &text).unwrap();
    let Inertia::Blocks { m11, m11_full, .. } = &d.inertia else {
        panic!("expected blocks");
    };
    assert!(m11_full);
    assert_eq!(m11[1].len(), 2);
}

#[test]
fn parses_point_masses_and_optional_tables() {
    let text = point_mass_base();
    let text = replaced(&text, "[lumped]\na = \"m * l\"\nb = \"a * g\"\n", "");
    let text = replaced(&text, "F = \"b * sin(th)\"", "F = \"m * g * l * sin(th)\"");
    let text = text[..text.find("[control]").unwrap()].to_string();
    let d = parse("test.toml", &text).unwrap();
    assert!(d.control.is_none());
    assert!(d.lumped.is_empty());
    let Inertia::Bodies {
        point_masses: pms, ..
    } = &d.inertia
    else {
        panic!("expected point masses");
    };
    assert_eq!(sexp(&pms[1].position[0]), "(+ x (* l (cos th)))");
}

#[test]
fn spans_point_into_multi_line_strings() {
    let e = err("F = \"b * sin(th)\"", "F = \"\"\"\nb * sin(tth)\"\"\"");
    expect(&e, ErrorKind::UnknownIdentifier, 26, 9, "tth", "`tth`");
}

#[test]
fn escaped_strings_point_at_the_whole_string() {
    let e = err("F = \"b * sin(th)\"", "F = \"b * sin(\\u0074th)\"");
    expect(
        &e,
        ErrorKind::UnknownIdentifier,
        25,
        5,
        "\"b * sin(\\u0074th)\"",
        "`tth`",
    );
    let text = replaced(BASE, "F = \"b * sin(th)\"", "F = \"b * sin(\\u0074h)\"");
    assert_eq!(
        sexp(
            parse("test.toml", &text)
                .unwrap()
                .potential
                .f
                .as_ref()
                .unwrap()
        ),
        "(* b (sin th))"
    );
}

#[test]
fn literal_strings_are_verbatim() {
    let e = err("F = \"b * sin(th)\"", "F = 'b * sin(th) \\ 2'");
    expect(&e, ErrorKind::Syntax, 25, 18, "\\", "unexpected character");
}
