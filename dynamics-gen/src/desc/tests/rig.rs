//! The `[rig]` table: its keys in `--rig`'s words, each bad value located.

use super::*;

fn with_rig(table: &str) -> String {
    format!("{BASE}\n[rig]\n{table}")
}

#[test]
fn a_rig_table_becomes_the_rig_words_in_file_order() {
    let text = with_rig(
        "rate = 500\nencoder = [2048, 4096, 1024]\nvelocity = \"diff\"\ntravel = [[-2.0, 2.0], \"free\"]\nrollout = true\n",
    );
    let d = parse("test.toml", &text).unwrap();
    let rig = d.rig.expect("a [rig] table");
    assert_eq!(
        rig.words,
        "rate=500 encoder=2048,4096,1024 velocity=diff travel=-2.0:2.0,free rollout=on"
    );
    let r = dynamics_api::rig::Rig::default()
        .parse_onto(&rig.words, 2, "[rig]")
        .unwrap();
    assert_eq!(r.rate, 500.0);
    assert_eq!(&r.encoder[..3], &[2048, 4096, 1024]);
    assert_eq!(r.travel[0], (-2.0, 2.0));
    assert_eq!(r.travel[1], (f64::NEG_INFINITY, f64::INFINITY));
    assert!(r.rollout);
    assert_eq!(d.travel, None);
}

#[test]
fn a_bad_rig_value_is_located_at_its_key() {
    let text = with_rig("rate = 1000\nencoder = 2048.5\n");
    let e = parse("test.toml", &text).unwrap_err();
    let line = text.lines().position(|l| l.starts_with("encoder")).unwrap() + 1;
    expect(
        &e,
        ErrorKind::InvalidValue,
        line,
        1,
        "encoder = 2048.5",
        "not a whole number",
    );
    let text = with_rig("delay = 1\nrate = -3\n");
    let e = parse("test.toml", &text).unwrap_err();
    let line = text.lines().position(|l| l.starts_with("rate")).unwrap() + 1;
    expect(
        &e,
        ErrorKind::InvalidValue,
        line,
        1,
        "rate = -3",
        "out of range",
    );
    let text = with_rig("travel = [[2.0, -2.0]]\n");
    let e = parse("test.toml", &text).unwrap_err();
    assert!(e.message.contains("not below upper"), "{e}");
    let text = with_rig("encodr = 2048\n");
    let e = parse("test.toml", &text).unwrap_err();
    assert!(e.message.contains("unknown key `encodr`"), "{e}");
    let text = with_rig("velocity = \"observer filter\"\n");
    let e = parse("test.toml", &text).unwrap_err();
    assert!(e.message.contains("cannot take"), "{e}");
    let text = with_rig("encoder = [2048, 2048]\n");
    let e = parse("test.toml", &text).unwrap_err();
    assert!(e.message.contains("expected 1 or 3 counts"), "{e}");
}

#[test]
fn a_rig_table_needs_a_control_table() {
    let start = BASE.find("[control]").unwrap();
    let text = format!("{}[rig]\nrate = 1000\n", &BASE[..start]);
    let e = parse("test.toml", &text).unwrap_err();
    assert_eq!(e.kind, ErrorKind::MissingBlock, "{e}");
    assert!(e.message.contains("without a [control] table"), "{e}");
}
