//! Invalid values: non-finite numbers, unknown keys, wrong types, bad signs.

use super::*;

#[test]
fn non_finite_parameter() {
    let e = err("l = { value = 0.5", "l = { value = inf");
    expect(
        &e,
        ErrorKind::InvalidValue,
        12,
        15,
        "inf",
        "not a finite number",
    );
    let e = err("ke = 3", "ke = nan");
    expect(
        &e,
        ErrorKind::InvalidValue,
        34,
        6,
        "nan",
        "not a finite number",
    );
}

#[test]
fn unknown_key() {
    let e = err("source = \"tests\"", "sources = \"tests\"");
    expect(
        &e,
        ErrorKind::InvalidValue,
        4,
        1,
        "sources",
        "unknown field `sources`",
    );
    let e = err("[lumped]", "[lumpd]");
    expect(
        &e,
        ErrorKind::InvalidValue,
        15,
        2,
        "lumpd",
        "unknown field `lumpd`",
    );
    let e = err(
        "m = { value = 1, unit = \"kg\" }",
        "m = { value = 1, units = \"kg\" }",
    );
    expect(
        &e,
        ErrorKind::InvalidValue,
        11,
        18,
        "units",
        "unknown field `units`",
    );
}

#[test]
fn wrong_types() {
    let e = err("m = { value = 1,", "m = { value = \"1\",");
    expect(
        &e,
        ErrorKind::InvalidValue,
        11,
        15,
        "\"1\"",
        "invalid type: string \"1\"",
    );
    let e = err("passive = \"th\"", "passive = [\"th\"]");
    expect(
        &e,
        ErrorKind::InvalidValue,
        8,
        11,
        "[\"th\"]",
        "invalid type",
    );
    let e = err("F = \"b * sin(th)\"", "F = 2");
    expect(&e, ErrorKind::InvalidValue, 25, 5, "2", "invalid type");
}

#[test]
fn invalid_rust_type_name() {
    let e = err("name = \"Cart\"", "name = \"cart_pole\"");
    expect(
        &e,
        ErrorKind::InvalidValue,
        2,
        9,
        "cart_pole",
        "not a valid Rust type name",
    );
    let e = err("name = \"Cart\"", "name = \"Cart Pole\"");
    expect(
        &e,
        ErrorKind::InvalidValue,
        2,
        9,
        "Cart Pole",
        "UpperCamelCase",
    );
}

#[test]
fn invalid_names() {
    let e = err("active = [\"x\", \"y\"]", "active = [\"x\", \"y 2\"]");
    expect(
        &e,
        ErrorKind::InvalidValue,
        7,
        17,
        "y 2",
        "`y 2` is not a valid name",
    );
    let e = err("g = { value", "\"2g\" = { value");
    expect(&e, ErrorKind::InvalidValue, 13, 2, "2g", "not a valid name");
    let e = err("b = \"a * g\"", "fn = \"a * g\"");
    expect(&e, ErrorKind::InvalidValue, 17, 1, "fn", "Rust keyword");
}

#[test]
fn errors_display_with_location() {
    let e = err("F = \"b * sin(th)\"", "F = \"b * sin(tth)\"");
    let shown = e.to_string();
    assert!(shown.contains("test.toml:25:14"), "{shown}");
    assert!(shown.contains("^^^"), "{shown}");
}

#[test]
fn empty_file_and_crlf() {
    let e = parse("empty.toml", "").unwrap_err();
    expect(
        &e,
        ErrorKind::MissingBlock,
        1,
        1,
        "",
        "missing table [system]",
    );
    let crlf = BASE.replace('\n', "\r\n");
    assert!(parse("crlf.toml", &crlf).is_ok());
    let e = err_in(
        &crlf,
        "F = \"b * sin(th)\"",
        "F = \"\"\"\r\nb * sin(tth)\"\"\"",
    );
    expect(&e, ErrorKind::UnknownIdentifier, 26, 9, "tth", "`tth`");
}

/// `[control] swing_law` and `spong`: the law named must exist; the gains have one entry per
/// active coordinate, the servo's positive, the pump's not zero.
#[test]
fn spong_gains_and_swing_law() {
    let good = "ke = 3\nswing_law = \"spong\"\nspong = { kp = [20, 20], kd = [5, 5], ke = [-10, 4], sat = 50 }";
    let text = replaced(BASE, "ke = 3", good);
    let d = parse("test.toml", &text).unwrap();
    let c = d.control.unwrap();
    assert_eq!(c.swing_law.map(|l| l.value), Some(SwingLawName::Spong));
    let s = c.spong.unwrap();
    assert_eq!(s.ke.value, vec![-10.0, 4.0]);
    assert_eq!(s.sat.map(|x| x.value), Some(50.0));

    let e = err("ke = 3", "ke = 3\nswing_law = \"pfl\"");
    expect(
        &e,
        ErrorKind::InvalidValue,
        35,
        13,
        "\"pfl\"",
        "unknown swing law `pfl`",
    );
    // The law without its gains: the command line's defaults (or --spong-gains) give them.
    let text = replaced(BASE, "ke = 3", "ke = 3\nswing_law = \"spong\"");
    assert!(parse("test.toml", &text)
        .unwrap()
        .control
        .unwrap()
        .spong
        .is_none());
    let e = err(
        "ke = 3",
        "ke = 3\nspong = { kp = [20], kd = [5, 5], ke = [-10, 4] }",
    );
    expect(&e, ErrorKind::WrongSize, 35, 16, "[20]", "`kp`");
    let e = err(
        "ke = 3",
        "ke = 3\nspong = { kp = [20, -1], kd = [5, 5], ke = [-10, 4] }",
    );
    expect(
        &e,
        ErrorKind::InvalidValue,
        35,
        16,
        "[20, -1]",
        "not positive",
    );
    let e = err(
        "ke = 3",
        "ke = 3\nspong = { kp = [20, 1], kd = [5, 5], ke = [0, 4] }",
    );
    expect(&e, ErrorKind::InvalidValue, 35, 43, "[0, 4]", "zero entry");
    let e = err(
        "ke = 3",
        "ke = 3\nspong = { kp = [20, 1], kd = [5, 5], ke = [1, 4], sat = -2 }",
    );
    expect(
        &e,
        ErrorKind::InvalidValue,
        35,
        57,
        "-2",
        "`sat` must be positive",
    );
    let e = err("ke = 3", "ke = 3\nspong = { kp = [20, 1], kd = [5, 5] }");
    expect(
        &e,
        ErrorKind::MissingBlock,
        35,
        9,
        "{ kp = [20, 1], kd = [5, 5] }",
        "missing key `ke`",
    );
}
