//! The Markdown of README.md and docs/, read once for the tests that check it
//! (`docs_descriptions`, `docs_links`, `docs_shell`): the pages, their fenced code blocks,
//! and their text outside those blocks.
//!
//! Fences follow CommonMark: a line whose text (after its indentation) starts with three or
//! more backticks or tildes opens a block, the rest of the line being the info string; a line
//! of at least as many of the same character and nothing else closes it (a block left open
//! runs to the end of the page). Up to the opening fence's indentation is removed from each
//! line of the block, so a block inside a list item reads as it would on its own.
#![allow(dead_code)] // each test crate compiles this module; not all of them use all of it

use std::path::{Path, PathBuf};

/// The workspace root (the root package's folder).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md, then every `.md` file under docs/, depth first in name order.
pub fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("dir entry").path())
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

/// A page's text.
pub fn read(page: &Path) -> String {
    std::fs::read_to_string(page).unwrap_or_else(|e| panic!("{}: {e}", page.display()))
}

/// A page's path relative to the workspace root, for messages.
pub fn name(page: &Path) -> String {
    page.strip_prefix(root())
        .unwrap_or(page)
        .display()
        .to_string()
}

/// A fenced code block.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// `page:line` of its opening fence (1-based line).
    pub at: String,
    /// The opening fence's info string, split at whitespace (`["toml", "description"]`).
    pub info: Vec<String>,
    /// Its lines, each ending in `\n`, with the fence's indentation removed.
    pub text: String,
}

impl Block {
    /// The value of `key=value` in the info string.
    pub fn key(&self, key: &str) -> Option<&str> {
        self.info
            .iter()
            .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
    }

    /// The info string's first word (the language), if any.
    pub fn lang(&self) -> Option<&str> {
        self.info.first().map(String::as_str)
    }
}

/// An open fence: its character, length and indentation, and the block being read.
struct Open {
    fence: char,
    len: usize,
    indent: usize,
    block: Block,
}

/// Each line of `text` as prose (`None`) or as part of a block, fences included
/// (`Some(k)`, the block's index), and the blocks; `page` names them in [`Block::at`].
fn scan(page: &str, text: &str) -> (Vec<Option<usize>>, Vec<Block>) {
    let mut lines = Vec::new();
    let mut blocks = Vec::new();
    let mut open: Option<Open> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        let run = |c: char| t.chars().take_while(|&x| x == c).count();
        match &mut open {
            Some(o) if run(o.fence) >= o.len && t[run(o.fence)..].trim().is_empty() => {
                blocks.push(open.take().expect("open").block);
                lines.push(Some(blocks.len() - 1));
            }
            Some(o) => {
                o.block
                    .text
                    .push_str(line.get(indent.min(o.indent)..).unwrap_or(t));
                o.block.text.push('\n');
                lines.push(Some(blocks.len()));
            }
            None => {
                let fence = ['`', '~'].into_iter().find(|&c| run(c) >= 3);
                match fence {
                    Some(c) => {
                        let len = run(c);
                        open = Some(Open {
                            fence: c,
                            len,
                            indent,
                            block: Block {
                                at: format!("{page}:{}", i + 1),
                                info: t[len..].split_whitespace().map(str::to_string).collect(),
                                text: String::new(),
                            },
                        });
                        lines.push(Some(blocks.len()));
                    }
                    None => lines.push(None),
                }
            }
        }
    }
    if let Some(o) = open {
        blocks.push(o.block);
    }
    (lines, blocks)
}

/// The fenced blocks of `text`, the text of the page `page` (which names them).
pub fn blocks(page: &str, text: &str) -> Vec<Block> {
    scan(page, text).1
}

/// Every fenced block of every page, in page order.
pub fn all_blocks() -> Vec<Block> {
    pages()
        .iter()
        .flat_map(|p| blocks(&name(p), &read(p)))
        .collect()
}

/// The text outside fenced blocks, one entry per line of `text` (a block's lines, its
/// fences included, are empty strings).
pub fn prose(text: &str) -> Vec<String> {
    let (kinds, _) = scan("", text);
    text.lines()
        .zip(kinds)
        .map(|(line, kind)| match kind {
            None => line.to_string(),
            Some(_) => String::new(),
        })
        .collect()
}
