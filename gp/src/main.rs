//! The `servogp` command line.
fn main() {}
