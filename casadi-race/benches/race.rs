//! The race (written below).
fn main() {}
