//! Helpers of tests/fmi_fuzz.rs (a directory module, so cargo does not build it as a test).

pub mod gen;
pub mod master;
pub mod ops;
pub mod other;
pub mod states;
