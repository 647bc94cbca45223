//! A scene file: the net, its opening, the twine law, the loads, the flow and the solver
//! settings (JSON, serde). Every field has the paper's default, so `{}` is the paper circle.
//!
//! ```json
//! {
//!   "net": {"meshes_around": 100, "meshes_along": 52, "mesh_side": 0.05},
//!   "opening": {"shape": "ellipse", "a": 0.8, "b": 0.8},
//!   "law": {"k": [2777, -7884, 86618]},
//!   "loads": {"model": "paper", "drag_per_knot": 0.03, "lift_per_knot": 0.016,
//!             "reference_speed": 1},
//!   "flow": [1, 0, 0],
//!   "solver": {"method": "newton", "tolerance": 1e-6, "max_iterations": 200}
//! }
//! ```
//! `"net"` may instead be `{"file": "net.json"}` (a net file, path relative to the scene file)
//! or an inline net file object (`nodes`, `twines`, `fixed`, `loads`).

use crate::model::{LoadModel, TwineLaw};
use crate::net::{CodendSpec, NetFile, Opening};
use serde::{Deserialize, Serialize};

/// Where the net comes from.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum NetSource {
    /// The generated diamond-mesh cod-end.
    Codend(CodendSpec),
    /// A net file on disk.
    File { file: String },
    /// A net given inline.
    Inline(NetFile),
}

impl Default for NetSource {
    fn default() -> Self {
        NetSource::Codend(CodendSpec::paper())
    }
}

/// Minimisation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Damped Newton with the exact sparse Hessian (the fast default).
    #[default]
    Newton,
    /// The paper's Polak–Ribière+ conjugate gradient (the baseline).
    Cg,
}

/// Solver settings of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    pub method: Method,
    /// Largest nodal residual force at which a solve stops, N.
    pub tolerance: f64,
    /// Iteration cap per solve (Newton steps or CG directions).
    pub max_iterations: usize,
    /// Most halvings of an input change tried by continuation before a step gives up.
    pub max_continuation_depth: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Newton,
            tolerance: 1e-6,
            max_iterations: 200,
            max_continuation_depth: 5,
        }
    }
}

impl SolverSettings {
    /// The default iteration cap of a method.
    pub fn default_max_iterations(method: Method) -> usize {
        match method {
            Method::Newton => 200,
            Method::Cg => 200_000,
        }
    }
}

/// A whole scene.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    pub net: NetSource,
    pub opening: Opening,
    pub law: TwineLaw,
    pub loads: LoadModel,
    /// Water velocity relative to the opening frame, m/s.
    pub flow: [f64; 3],
    pub solver: SolverSettings,
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            net: NetSource::default(),
            opening: Opening::paper_circle(),
            law: TwineLaw::paper(),
            loads: LoadModel::paper(),
            flow: [1.0, 0.0, 0.0],
            solver: SolverSettings::default(),
        }
    }
}

impl SceneConfig {
    /// A built-in scene by name: `paper-circle`, `paper-ellipse`, `paper-square`,
    /// `paper-four-knots` (N = 100, M = 52, l0 = 0.05 m, the paper's law and loads, 1 m/s).
    pub fn builtin(name: &str) -> Option<Self> {
        let opening = match name {
            "paper-circle" => Opening::Ellipse { a: 0.8, b: 0.8 },
            "paper-ellipse" => Opening::Ellipse { a: 0.8, b: 0.4 },
            "paper-square" => Opening::Rectangle { a: 0.8, b: 0.8 },
            "paper-four-knots" => Opening::FourKnots { a: 0.8, b: 0.8 },
            _ => return None,
        };
        Some(SceneConfig {
            opening,
            ..Default::default()
        })
    }

    /// Names accepted by [`SceneConfig::builtin`].
    pub const BUILTIN: [&'static str; 4] = [
        "paper-circle",
        "paper-ellipse",
        "paper-square",
        "paper-four-knots",
    ];

    /// Parses a scene from JSON text.
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| format!("invalid scene JSON: {e}"))
    }
}
