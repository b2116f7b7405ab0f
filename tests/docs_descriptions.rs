//! The descriptions in README.md and docs/ are true: every TOML block whose info string is
//! `toml description` loads as a description (parsed, derived and checked, `[control]`
//! included), and every block marked `toml same-as=<id>` (the inertia and potential tables
//! of the description marked `id=<id>`, given another way) gives that description's `M`, `h`
//! and `F` at sampled states. A block that is neither is plain text.

mod markdown;

use dynamics_gen::model::{load, Model};
use markdown::{all_blocks, blocks, Block};
use std::collections::BTreeMap;

fn is_toml(b: &Block) -> bool {
    b.lang() == Some("toml")
}

#[test]
fn every_description_block_loads() {
    let mut n = 0;
    for b in all_blocks()
        .iter()
        .filter(|b| is_toml(b) && b.info.iter().any(|w| w == "description"))
    {
        load(&b.at, &b.text).unwrap_or_else(|e| panic!("{}: {e}\n{}", b.at, b.text));
        n += 1;
    }
    assert!(n >= 1, "no block is marked `toml description`");
}

#[test]
fn every_same_as_block_gives_its_descriptions_terms() {
    let all = all_blocks();
    let templates: BTreeMap<&str, &Block> = all
        .iter()
        .filter(|b| is_toml(b))
        .filter_map(|b| Some((b.key("id")?, b)))
        .collect();
    let mut n = 0;
    for b in all.iter().filter(|b| is_toml(b)) {
        let Some(id) = b.key("same-as") else {
            continue;
        };
        let t = templates
            .get(id)
            .unwrap_or_else(|| panic!("{}: no block is marked `id={id}`", b.at));
        let reference = load(&t.at, &t.text).unwrap_or_else(|e| panic!("{e}"));
        let (start, end) = inertia_and_potential(&t.text)
            .unwrap_or_else(|| panic!("{}: no [mass_matrix] .. [control] to replace", t.at));
        let text = format!("{}{}\n{}", &t.text[..start], b.text, &t.text[end..]);
        let m = load(&b.at, &text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", b.at));
        assert_same(&reference, &m, &b.at);
        n += 1;
    }
    assert!(
        n >= 3,
        "the worked examples: point masses, planar and spatial bodies"
    );
}

/// The byte range of a description's inertia and potential tables: from the first of
/// `[mass_matrix]`, `[[point_mass]]`, `[[body]]` (with the comment lines just above it) to
/// `[control]`.
fn inertia_and_potential(text: &str) -> Option<(usize, usize)> {
    let start = ["[mass_matrix]", "[[point_mass]]", "[[body]]"]
        .iter()
        .filter_map(|h| text.find(&format!("\n{h}")))
        .min()?
        + 1;
    let end = text.find("\n[control]")? + 1;
    Some((start, end))
}

fn assert_same(a: &Model, b: &Model, at: &str) {
    let n = a.n_active();
    assert_eq!(n, b.n_active(), "{at}: the number of active coordinates");
    for k in 0..20 {
        let q1: Vec<f64> = (0..n)
            .map(|j| 0.3 * k as f64 - 2.0 + 0.1 * j as f64)
            .collect();
        let q1d: Vec<f64> = (0..n).map(|j| 0.1 * k as f64 - 0.2 * j as f64).collect();
        let (q2, q2d) = (0.37 * k as f64 - 3.0, 1.0 - 0.05 * k as f64);
        let x = a.evaluate(&q1, q2, &q1d, q2d).unwrap();
        let y = b.evaluate(&q1, q2, &q1d, q2d).unwrap();
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-12 * (1.0 + p.abs());
        for i in 0..n {
            for j in 0..n {
                assert!(close(x.m11[i][j], y.m11[i][j]), "{at}: M11");
            }
            assert!(close(x.m12[i], y.m12[i]), "{at}: M12");
            assert!(close(x.h1[i], y.h1[i]), "{at}: h1");
        }
        assert!(close(x.m22, y.m22), "{at}: M22");
        assert!(close(x.h2, y.h2), "{at}: h2");
        assert!(close(x.f, y.f), "{at}: F");
    }
}

#[test]
fn the_block_reader_keeps_indentation_and_info() {
    let page = "1. text\n\n   ```toml description id=x\n   [a]\n     b = 1\n  c\n   ```\n\
                ````sh\n```toml\n````\n~~~\n```\n~~~\n```sh\nls\n";
    let b = blocks("p.md", page);
    assert_eq!(b.len(), 4, "{b:?}");
    assert_eq!(b[0].at, "p.md:3");
    assert_eq!(b[0].text, "[a]\n  b = 1\nc\n");
    assert_eq!(b[0].key("id"), Some("x"));
    assert!(is_toml(&b[0]) && !is_toml(&b[1]));
    // A longer fence holds a shorter one; a fence of the other character does not close.
    assert_eq!((b[1].lang(), b[1].text.as_str()), (Some("sh"), "```toml\n"));
    assert_eq!((b[2].lang(), b[2].text.as_str()), (None, "```\n"));
    // A block left open runs to the end of the page.
    assert_eq!((b[3].at.as_str(), b[3].text.as_str()), ("p.md:14", "ls\n"));
}
