//! Net topology and geometry: knots (nodes), twines (node pairs with rest lengths) and the set of
//! fixed nodes — any connection graph, as in Definition 2.1 of Le Dret et al.
//!
//! This module depends on nothing else in the crate. Positions are in metres, in the opening
//! frame: x along the net axis from the opening towards the cod-end, opening in the plane x = 0.

mod codend;
mod diamond;
mod error;
mod file;
mod mesh;
mod mirror;
mod opening;
mod square;
mod t90;

pub use codend::{Codend, CodendSpec, CONE_STRETCH};
pub use error::NetError;
pub use file::NetFile;
pub use mesh::{Corner, Face, MeshType, OpeningMeasure};
pub use mirror::{reflect, reflect_in, Mirror};
pub use opening::Opening;

use nalgebra::Vector3;

/// A twine between two knots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twine {
    /// First end node index.
    pub a: usize,
    /// Second end node index.
    pub b: usize,
    /// Natural (unstretched) length, m. Strictly positive and finite.
    pub rest_length: f64,
}

/// A net: node positions, twines and fixed nodes.
///
/// Invariants (checked by [`Net::validate`], which every constructor calls): at least one node and
/// one twine, every position finite, every twine joins two distinct existing nodes with a finite
/// positive rest length, `fixed.len() == nodes.len()`, and at least one node is free.
#[derive(Clone, Debug, PartialEq)]
pub struct Net {
    /// Node positions, m.
    pub nodes: Vec<Vector3<f64>>,
    /// Twines.
    pub twines: Vec<Twine>,
    /// `fixed[i]` is true when node i is held in place (an opening knot).
    pub fixed: Vec<bool>,
    /// Optional dead load per node, N (added to the flow loads).
    pub loads: Option<Vec<Vector3<f64>>>,
}

impl Net {
    /// Builds and validates a net.
    pub fn new(
        nodes: Vec<Vector3<f64>>,
        twines: Vec<Twine>,
        fixed: Vec<bool>,
        loads: Option<Vec<Vector3<f64>>>,
    ) -> Result<Self, NetError> {
        let net = Net {
            nodes,
            twines,
            fixed,
            loads,
        };
        net.validate()?;
        Ok(net)
    }

    /// Checks the invariants listed on [`Net`].
    pub fn validate(&self) -> Result<(), NetError> {
        let n = self.nodes.len();
        if n == 0 {
            return Err(NetError::Empty("the net has no nodes".into()));
        }
        if self.twines.is_empty() {
            return Err(NetError::Empty("the net has no twines".into()));
        }
        if self.fixed.len() != n {
            return Err(NetError::Inconsistent(format!(
                "{} fixed flags for {} nodes",
                self.fixed.len(),
                n
            )));
        }
        for (i, p) in self.nodes.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(NetError::NonFinite(format!("node {i} position {p:?}")));
            }
        }
        for (k, t) in self.twines.iter().enumerate() {
            if t.a >= n || t.b >= n {
                return Err(NetError::MissingNode {
                    twine: k,
                    node: t.a.max(t.b),
                    nodes: n,
                });
            }
            if t.a == t.b {
                return Err(NetError::Inconsistent(format!(
                    "twine {k} joins node {} to itself",
                    t.a
                )));
            }
            if !(t.rest_length.is_finite() && t.rest_length > 0.0) {
                return Err(NetError::BadLength {
                    twine: k,
                    length: t.rest_length,
                });
            }
        }
        if let Some(loads) = &self.loads {
            if loads.len() != n {
                return Err(NetError::Inconsistent(format!(
                    "{} loads for {} nodes",
                    loads.len(),
                    n
                )));
            }
            for (i, f) in loads.iter().enumerate() {
                if !f.iter().all(|v| v.is_finite()) {
                    return Err(NetError::NonFinite(format!("load on node {i}: {f:?}")));
                }
            }
        }
        if self.fixed.iter().all(|&f| f) {
            return Err(NetError::Inconsistent("every node is fixed".into()));
        }
        Ok(())
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of free (not fixed) nodes.
    pub fn free_count(&self) -> usize {
        self.fixed.iter().filter(|&&f| !f).count()
    }

    /// Current length of twine `k` for the given positions, m.
    pub fn twine_length(&self, positions: &[Vector3<f64>], k: usize) -> f64 {
        let t = self.twines[k];
        (positions[t.b] - positions[t.a]).norm()
    }
}
