//! Every relative link and `#anchor` in README.md and docs/ resolves, and every page of docs/
//! is linked from docs/index.md. Anchors are made from headings as a forge makes them
//! (GitHub's rule: lower case, punctuation other than `-` and `_` dropped, spaces to `-`,
//! `-1`, `-2` for repeats). The one exception is the list under `## Coming` in docs/index.md:
//! a page listed there may not exist yet; once it does, its links are checked like any other.

mod markdown;

use markdown::{pages, prose, read, root};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A line with its inline code spans removed.
fn without_code(line: &str) -> String {
    let mut out = String::new();
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// The anchor a forge gives a heading's text.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every anchor of a page.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    for line in prose(text) {
        let t = line.trim_start();
        let hashes = t.chars().take_while(|c| *c == '#').count();
        if (1..=6).contains(&hashes) && t[hashes..].starts_with(' ') {
            let base = slug(&t[hashes..].replace('`', ""));
            let n = seen.entry(base.clone()).or_insert(0);
            out.insert(if *n == 0 { base } else { format!("{base}-{n}") });
            *n += 1;
        }
    }
    out
}

/// `(line number, target)` of every inline link and image of a page.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in prose(text).iter().enumerate() {
        let line = without_code(line);
        let mut rest = line.as_str();
        while let Some(k) = rest.find("](") {
            rest = &rest[k + 2..];
            if let Some(end) = rest.find(')') {
                let target = rest[..end].split_whitespace().next().unwrap_or("");
                out.push((i + 1, target.to_string()));
                rest = &rest[end..];
            }
        }
    }
    out
}

/// The pages listed under `## Coming` in docs/index.md, as paths.
fn coming() -> BTreeSet<PathBuf> {
    let index = root().join("docs/index.md");
    let text = read(&index);
    let start = text
        .find("\n## Coming\n")
        .expect("docs/index.md has a `## Coming` section");
    let section = &text[start + 1..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |k| k + 3)];
    links(section)
        .into_iter()
        .map(|(_, t)| normal(&root().join("docs").join(t)))
        .collect()
}

/// `a/b/../c` as `a/c`, without touching the file system.
fn normal(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let coming = coming();
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = read(&page);
        let dir = page.parent().expect("parent");
        for (line, target) in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") || target.is_empty() {
                continue;
            }
            checked += 1;
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                normal(&dir.join(file))
            };
            let at = format!("{}:{line}: {target}", page.display());
            if !path.exists() {
                if !coming.contains(&path) {
                    broken.push(format!("{at}: no such file"));
                }
                continue;
            }
            if let Some(a) = anchor {
                if path.extension().is_some_and(|x| x == "md") {
                    let t = read(&path);
                    if !anchors(&t).contains(a) {
                        broken.push(format!("{at}: no heading makes `#{a}`"));
                    }
                }
            }
        }
    }
    assert!(
        checked > 50,
        "only {checked} links found: the parser is broken"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_page_is_linked_from_the_index() {
    let index = root().join("docs/index.md");
    let text = read(&index);
    let linked: BTreeSet<PathBuf> = links(&text)
        .into_iter()
        .map(|(_, t)| normal(&root().join("docs").join(t.split('#').next().unwrap_or(""))))
        .collect();
    let missing: Vec<_> = pages()
        .into_iter()
        .skip(1)
        .filter(|p| *p != index && !linked.contains(&normal(p)))
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "not linked from docs/index.md: {missing:?}"
    );
}

#[test]
fn the_checker_finds_what_it_should() {
    let page = "# Tuning gains: `underactuated tune`\n## A\n## A\n```sh\n# not a heading\n[x](nope.md)\n```\nSee [b](#a-1) and `[c](code.md)`, ![i](p.png).\n";
    let a = anchors(page);
    assert!(a.contains("tuning-gains-underactuated-tune") && a.contains("a") && a.contains("a-1"));
    assert!(!a.contains("not-a-heading"));
    let l: Vec<String> = links(page).into_iter().map(|(_, t)| t).collect();
    assert_eq!(l, ["#a-1", "p.png"]);
    assert_eq!(
        slug("`[[point_mass]]`".replace('`', "").as_str()),
        "point_mass"
    );
}
