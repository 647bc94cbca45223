//! Errors of net construction and net files. Messages say what was wrong and the value.

use std::fmt;

/// A net that cannot be built or read.
#[derive(Clone, Debug, PartialEq)]
pub enum NetError {
    /// No nodes, or no twines, or no meshes.
    Empty(String),
    /// A twine names a node that does not exist.
    MissingNode {
        twine: usize,
        node: usize,
        nodes: usize,
    },
    /// A rest length or mesh side that is zero, negative or not finite, m.
    BadLength { twine: usize, length: f64 },
    /// A coordinate, load or parameter that is NaN or infinite.
    NonFinite(String),
    /// Array sizes or flags that do not fit together.
    Inconsistent(String),
    /// An opening the net cannot span: two neighbouring fixed knots further apart than the
    /// twines between them can reach unstretched.
    Unreachable {
        gap: f64,
        reach: f64,
        first_knot: usize,
    },
    /// A bad opening size or shape parameter.
    BadOpening(String),
    /// A net file that could not be read or parsed.
    File(String),
}

impl fmt::Display for NetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NetError::Empty(s) => write!(f, "empty net: {s}"),
            NetError::MissingNode { twine, node, nodes } => write!(
                f,
                "twine {twine} refers to node {node}, but the net has only {nodes} nodes"
            ),
            NetError::BadLength { twine, length } => write!(
                f,
                "twine {twine} has rest length {length} m; it must be finite and > 0"
            ),
            NetError::NonFinite(s) => write!(f, "non-finite value: {s}"),
            NetError::Inconsistent(s) => write!(f, "inconsistent net: {s}"),
            NetError::Unreachable {
                gap,
                reach,
                first_knot,
            } => write!(
                f,
                "the opening cannot be reached by the net: fixed knots from {first_knot} on are \
                 {gap:.6} m apart but the twines between them reach only {reach:.6} m unstretched"
            ),
            NetError::BadOpening(s) => write!(f, "bad opening: {s}"),
            NetError::File(s) => write!(f, "net file: {s}"),
        }
    }
}

impl std::error::Error for NetError {}
