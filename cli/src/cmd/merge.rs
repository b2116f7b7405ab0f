//! `merge --out DIR SHARD_DIR...`: joins the shards of a sweep into exactly the files one
//! unsharded run writes, then draws its figures.

use crate::cmd::sweep::MergeArgs;
use crate::report;
use anyhow::Result;
use std::path::Path;

/// Merges the shards.
pub fn run(a: MergeArgs) -> Result<()> {
    let dirs: Vec<&Path> = a.shards.iter().map(|p| p.as_path()).collect();
    sweep::merge(&a.out, &dirs)?;
    report::sweep::write_figures(&a.out)?;
    println!("merged {} shards into {}", dirs.len(), a.out.display());
    print!("{}", report::sweep::summary_text(&a.out)?);
    Ok(())
}
