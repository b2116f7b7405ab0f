//! The descriptions in README.md and docs/ are true: every TOML block whose info string is
//! `toml description` loads as a description (parsed, derived and checked, `[control]`
//! included), and every block marked `toml same-as=<id>` (the inertia and potential tables
//! of the description marked `id=<id>`, given another way) gives that description's `M`, `h`
//! and `F` at sampled states. A block that is neither is plain text.

use dynamics_gen::model::{load, Model};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A fenced block: the page and line it starts on, its info string, and its text with the
/// fence's indentation removed.
struct Block {
    at: String,
    info: Vec<String>,
    text: String,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .expect("docs/")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out
}

fn blocks(page: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(page).expect("page");
    let name = page
        .strip_prefix(root())
        .unwrap_or(page)
        .display()
        .to_string();
    let mut out = Vec::new();
    let mut open: Option<(usize, usize, Vec<String>, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim_start();
        match &mut open {
            Some((start, _, info, body)) if t.starts_with("```") => {
                out.push(Block {
                    at: format!("{name}:{}", *start + 1),
                    info: std::mem::take(info),
                    text: std::mem::take(body),
                });
                open = None;
            }
            Some((_, ind, _, body)) => {
                body.push_str(line.get(*ind..).unwrap_or(line.trim_start()));
                body.push('\n');
            }
            None if t.starts_with("```") => {
                let info = t[3..].split_whitespace().map(str::to_string).collect();
                open = Some((i, indent, info, String::new()));
            }
            None => {}
        }
    }
    out
}

fn all_blocks() -> Vec<Block> {
    pages().iter().flat_map(|p| blocks(p)).collect()
}

fn key<'a>(b: &'a Block, k: &str) -> Option<&'a str> {
    b.info
        .iter()
        .find_map(|w| w.strip_prefix(k)?.strip_prefix('='))
}

fn is_toml(b: &Block) -> bool {
    b.info.first().is_some_and(|l| l == "toml")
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
        .filter_map(|b| Some((key(b, "id")?, b)))
        .collect();
    let mut n = 0;
    for b in all.iter().filter(|b| is_toml(b)) {
        let Some(id) = key(b, "same-as") else {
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
    let dir = std::env::temp_dir().join(format!("docs-descriptions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("p.md");
    std::fs::write(
        &page,
        "1. text\n\n   ```toml description id=x\n   [a]\n     b = 1\n   ```\n```sh\nls\n```\n",
    )
    .unwrap();
    let b = blocks(&page);
    assert_eq!(b.len(), 2);
    assert_eq!(b[0].text, "[a]\n  b = 1\n");
    assert_eq!(key(&b[0], "id"), Some("x"));
    assert!(is_toml(&b[0]) && !is_toml(&b[1]));
    std::fs::remove_dir_all(&dir).unwrap();
}
