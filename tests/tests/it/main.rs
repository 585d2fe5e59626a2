//! The cross-crate tests, one binary (every test binary links Cranelift, so
//! one link instead of one per file): the simplified form keeps the
//! closed-loop J, and the architecture's invariants hold in the source.

mod architecture;
mod module_graph;
mod simplify_closed_loop;
