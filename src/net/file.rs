//! The JSON net file format (serde).
//!
//! ```json
//! {
//!   "nodes":  [[x, y, z], ...],            // positions, m: the initial configuration
//!   "twines": [[a, b, rest_length], ...],  // node indices (0-based) and rest length, m
//!   "fixed":  [i, ...],                    // indices of the nodes held in place
//!   "loads":  [[fx, fy, fz], ...]          // optional: a dead load per node, N
//! }
//! ```

use super::{Net, NetError, Twine};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The serialised form of a [`Net`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetFile {
    pub nodes: Vec<[f64; 3]>,
    pub twines: Vec<(usize, usize, f64)>,
    pub fixed: Vec<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loads: Option<Vec<[f64; 3]>>,
}

impl NetFile {
    /// Converts to a validated net.
    pub fn into_net(self) -> Result<Net, NetError> {
        let n = self.nodes.len();
        let mut fixed = vec![false; n];
        for &i in &self.fixed {
            if i >= n {
                return Err(NetError::Inconsistent(format!(
                    "fixed node {i} does not exist ({n} nodes)"
                )));
            }
            fixed[i] = true;
        }
        Net::new(
            self.nodes.iter().map(|p| Vector3::from(*p)).collect(),
            self.twines
                .iter()
                .map(|&(a, b, rest_length)| Twine { a, b, rest_length })
                .collect(),
            fixed,
            self.loads
                .map(|l| l.iter().map(|f| Vector3::from(*f)).collect()),
        )
    }

    /// The file form of a net.
    pub fn from_net(net: &Net) -> Self {
        NetFile {
            nodes: net.nodes.iter().map(|p| [p.x, p.y, p.z]).collect(),
            twines: net
                .twines
                .iter()
                .map(|t| (t.a, t.b, t.rest_length))
                .collect(),
            fixed: (0..net.nodes.len()).filter(|&i| net.fixed[i]).collect(),
            loads: net
                .loads
                .as_ref()
                .map(|l| l.iter().map(|f| [f.x, f.y, f.z]).collect()),
        }
    }
}

impl Net {
    /// Parses a net from JSON text.
    pub fn from_json(text: &str) -> Result<Net, NetError> {
        let file: NetFile =
            serde_json::from_str(text).map_err(|e| NetError::File(format!("invalid JSON: {e}")))?;
        file.into_net()
    }

    /// The net as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&NetFile::from_net(self)).expect("a net always serialises")
    }

    /// Reads a net file.
    pub fn load(path: &Path) -> Result<Net, NetError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| NetError::File(format!("cannot read {}: {e}", path.display())))?;
        Net::from_json(&text)
    }

    /// Writes a net file.
    pub fn save(&self, path: &Path) -> Result<(), NetError> {
        std::fs::write(path, self.to_json())
            .map_err(|e| NetError::File(format!("cannot write {}: {e}", path.display())))
    }
}
