//! A scene: the net, its opening, the twine law, the loads, the flow and the solver settings.
//! Every field has the paper's default, so `{}` is the paper circle. The file form (JSON, read
//! and checked by `scene_file.rs`):
//!
//! ```json
//! {
//!   "net": {"mesh": "diamond", "meshes_around": 100, "meshes_along": 52, "mesh_side": 0.05},
//!   "opening": {"shape": "ellipse", "a": 0.8, "b": 0.8},
//!   "law": {"k": [2777, -7884, 86618], "opening_stiffness": 0},
//!   "loads": {"model": "paper", "drag_per_knot": 0.03, "lift_per_knot": 0.016,
//!             "reference_speed": 1},
//!   "flow": [1, 0, 0],
//!   "catch": {"blocked_meshes": 0, "pressure_coefficient": 1.4, "water_density": 1025},
//!   "solver": {"method": "newton", "tolerance": 1e-6, "max_iterations": 200}
//! }
//! ```
//! `"net"` may instead be `{"file": "net.json"}` (a net file, path relative to the scene file)
//! or an inline net file object (`nodes`, `twines`, `fixed`, `loads`); `mesh` is `diamond`,
//! `t90` (with `knot_side`, m, default 0.01) or `square`.

use super::scene_file::SceneFile;
use crate::model::{LoadModel, TwineLaw};
use crate::net::{CodendSpec, MeshType, NetFile, Opening};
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

/// How the equilibrium is found when the loads follow the net (see `scene/follower.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FollowerMethod {
    /// The minimiser under the loads frozen at the guess, then the warm steps' corrector
    /// (Newton on the residual with the exact Jacobian, flexible GMRES, the work line search);
    /// where it fails, `NewtonKrylov`'s path.
    #[default]
    Corrector,
    /// The fixed point first, then inexact Newton on the residual (GMRES preconditioned by the
    /// elastic Hessian's Cholesky, pseudo-transient continuation): the default before
    /// `Corrector`, kept as the benchmarks' baseline.
    NewtonKrylov,
    /// Fixed point: minimise under loads frozen at the current shape, re-evaluate, repeat.
    Picard,
}

/// How a warm step (new inputs from a converged equilibrium) is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum StepMethod {
    /// Extrapolate the recent equilibria along the input path, correct by Newton on the true
    /// residual with a kept preconditioner (`scene/continuation.rs`); the minimisation path
    /// below only where that fails at the deepest sub-step.
    #[default]
    PredictorCorrector,
    /// The previous method: rescale the last equilibrium, minimise (and, for loads that follow
    /// the net, iterate on the loads). The baseline of the towing benchmark.
    Minimise,
}

/// How a cold solve starts (see `scene/cold.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ColdStart {
    /// Through the equilibrium on a circle where the guess on the opening is poor (a T90 or
    /// square net without knot bending on an ellipse), else from the guess.
    #[default]
    Auto,
    /// From the guess on the opening, always (the comparison of the benchmarks and tests).
    Direct,
}

/// Whether a scene that keeps the net's mirror symmetry solves the symmetric half only (see
/// `scene/symmetry.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Symmetry {
    /// Reduced to the mirror-symmetric displacements in z = 0 whenever the net, the opening,
    /// the flow (no z component) and the loads keep that symmetry; the full net otherwise.
    #[default]
    Auto,
    /// Always the full net (the comparison of the benchmarks and tests).
    Off,
}

/// Solver settings of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    pub method: Method,
    /// Largest nodal residual force at which a solve stops, N.
    pub tolerance: f64,
    /// The same relative to the largest nodal load of the step (0: off). When set, a solve
    /// stops at the smaller of the two, but not below the rounding floor of the residual
    /// (see `Scene::step_tolerance`): the absolute tolerance governs at towing speeds, the
    /// relative one at low flow, where 1e-6 N would exceed the loads themselves.
    pub relative_tolerance: f64,
    /// Iteration cap per solve (Newton steps or CG directions).
    pub max_iterations: usize,
    /// Most halvings of an input change tried by continuation before a step gives up.
    pub max_continuation_depth: usize,
    /// Most load re-evaluations per solve when the loads follow the net (Morison, catch):
    /// fixed-point updates and Newton–Krylov residuals together.
    pub max_load_updates: usize,
    /// Method for loads that follow the net.
    pub follower_method: FollowerMethod,
    /// Method of warm steps.
    pub step_method: StepMethod,
    /// How a cold solve starts.
    pub cold_start: ColdStart,
    /// Whether a mirror-symmetric scene solves half the net.
    pub symmetry: Symmetry,
    /// Memory the scene may take, MB: what grows with the net is sized before it is
    /// allocated and refused above this (`scene/budget.rs`).
    pub memory_limit_mb: usize,
    /// Wall-clock budget of one solve, the initial guess included, s (0: none). A solve that
    /// runs out ends unconverged, the scene at its last equilibrium.
    pub max_seconds: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Newton,
            tolerance: 1e-6,
            relative_tolerance: 0.0,
            max_iterations: 200,
            max_continuation_depth: 5,
            max_load_updates: 500,
            follower_method: FollowerMethod::Corrector,
            step_method: StepMethod::PredictorCorrector,
            cold_start: ColdStart::Auto,
            symmetry: Symmetry::Auto,
            memory_limit_mb: super::budget::DEFAULT_MEMORY_LIMIT_MB,
            max_seconds: 0.0,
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

/// The catch: the blocked meshes (an input, its starting value here) and the pressure law
/// `p = ½ ρ C |U|²` (Pa) on the netting behind the catch front.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CatchSettings {
    /// Mesh rows blocked by catch, counted from the cod-end (0 = no catch).
    pub blocked_meshes: f64,
    /// Pressure coefficient C (1.4).
    pub pressure_coefficient: f64,
    /// Water density ρ, kg/m³ (1025).
    pub water_density: f64,
}

impl Default for CatchSettings {
    fn default() -> Self {
        CatchSettings {
            blocked_meshes: 0.0,
            pressure_coefficient: 1.4,
            water_density: 1025.0,
        }
    }
}

impl CatchSettings {
    /// Catch pressure at flow speed `speed` (m/s), Pa.
    pub fn pressure(&self, speed: f64) -> f64 {
        0.5 * self.water_density * self.pressure_coefficient * speed * speed
    }

    /// Checks the coefficients are finite and >= 0 (the blocked meshes are checked as an input).
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("catch pressure coefficient", self.pressure_coefficient),
            ("water density", self.water_density),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}; it must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// A whole scene. Its file form (JSON) is `scene_file.rs`: the same settings, `mesh` inside
/// `net` and `opening_stiffness` inside `law`, every object refusing unknown fields.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "SceneFile", into = "SceneFile")]
pub struct SceneConfig {
    pub net: NetSource,
    /// The netting of a generated net (diamond for a net file, which has its own topology).
    pub mesh: MeshType,
    pub opening: Opening,
    pub law: TwineLaw,
    /// Mesh-opening stiffness `k_b` of the knots, N·m/rad (0: none, and no cost); generated
    /// nets only (it needs the meshes' corners).
    pub opening_stiffness: f64,
    pub loads: LoadModel,
    /// Water velocity relative to the opening frame, m/s.
    pub flow: [f64; 3],
    pub catch: CatchSettings,
    pub solver: SolverSettings,
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            net: NetSource::default(),
            mesh: MeshType::Diamond,
            opening: Opening::paper_circle(),
            law: TwineLaw::paper(),
            opening_stiffness: 0.0,
            loads: LoadModel::paper(),
            flow: [1.0, 0.0, 0.0],
            catch: CatchSettings::default(),
            solver: SolverSettings::default(),
        }
    }
}

impl SceneConfig {
    /// A built-in scene by name: `paper-circle`, `paper-ellipse`, `paper-square`,
    /// `paper-four-knots` (N = 100, M = 52, l0 = 0.05 m, the paper's law and loads, 1 m/s);
    /// `morison-circle`, `morison-ellipse` (the same nets under Morison drag) and
    /// `catch-circle` (Morison drag and 10 meshes of catch).
    pub fn builtin(name: &str) -> Option<Self> {
        let (opening, loads, blocked_meshes) = match name {
            "paper-circle" => (Opening::Ellipse { a: 0.8, b: 0.8 }, LoadModel::paper(), 0.0),
            "paper-ellipse" => (Opening::Ellipse { a: 0.8, b: 0.4 }, LoadModel::paper(), 0.0),
            "paper-square" => (
                Opening::Rectangle { a: 0.8, b: 0.8 },
                LoadModel::paper(),
                0.0,
            ),
            "paper-four-knots" => (
                Opening::FourKnots { a: 0.8, b: 0.8 },
                LoadModel::paper(),
                0.0,
            ),
            "morison-circle" => (
                Opening::Ellipse { a: 0.8, b: 0.8 },
                LoadModel::morison(),
                0.0,
            ),
            "morison-ellipse" => (
                Opening::Ellipse { a: 0.8, b: 0.4 },
                LoadModel::morison(),
                0.0,
            ),
            "catch-circle" => (
                Opening::Ellipse { a: 0.8, b: 0.8 },
                LoadModel::morison(),
                10.0,
            ),
            _ => return None,
        };
        Some(SceneConfig {
            opening,
            loads,
            catch: CatchSettings {
                blocked_meshes,
                ..Default::default()
            },
            ..Default::default()
        })
    }

    /// Names accepted by [`SceneConfig::builtin`].
    pub const BUILTIN: [&'static str; 7] = [
        "paper-circle",
        "paper-ellipse",
        "paper-square",
        "paper-four-knots",
        "morison-circle",
        "morison-ellipse",
        "catch-circle",
    ];

    /// Parses a scene from JSON text.
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| format!("invalid scene JSON: {e}"))
    }
}
