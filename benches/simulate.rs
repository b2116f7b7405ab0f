//! Simulated seconds per wall-clock second (written below).
fn main() {}
