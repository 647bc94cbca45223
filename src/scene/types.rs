//! What a scene takes and gives: the inputs a co-simulation changes between steps, the
//! outputs of an equilibrium, the report of a solve and the errors of a scene.

use super::budget::MemoryError;
use crate::model::LawError;
use crate::net::NetError;
use crate::solver::Termination;
use nalgebra::Vector3;
use std::fmt;

/// The inputs a co-simulation changes between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// Water velocity relative to the opening frame, m/s.
    pub flow: Vector3<f64>,
    /// Opening semi-axes (ellipse, four knots) or half-sides (rectangle), m.
    pub opening_a: f64,
    pub opening_b: f64,
    /// Mesh rows blocked by catch, counted from the cod-end (0 = no catch; fractional values
    /// blend linearly between whole rows), see [`crate::model::CatchRegion`].
    pub blocked_meshes: f64,
}

impl Inputs {
    /// The zero change of inputs (a difference of inputs: every component 0).
    pub fn no_change() -> Self {
        Inputs {
            flow: Vector3::zeros(),
            opening_a: 0.0,
            opening_b: 0.0,
            blocked_meshes: 0.0,
        }
    }

    /// Checks for NaN, infinities and non-positive sizes.
    pub fn validate(&self) -> Result<(), SceneError> {
        if !self.flow.iter().all(|v| v.is_finite()) {
            return Err(SceneError::BadInput(format!(
                "flow velocity ({}, {}, {}) m/s is not finite",
                self.flow.x, self.flow.y, self.flow.z
            )));
        }
        for (name, v) in [("opening a", self.opening_a), ("opening b", self.opening_b)] {
            if !v.is_finite() || v <= 0.0 {
                return Err(SceneError::BadInput(format!(
                    "{name} = {v} m; it must be finite and > 0"
                )));
            }
        }
        if !(self.blocked_meshes.is_finite() && self.blocked_meshes >= 0.0) {
            return Err(SceneError::BadInput(format!(
                "catch blocked meshes = {}; it must be finite and >= 0",
                self.blocked_meshes
            )));
        }
        Ok(())
    }

    pub(super) fn lerp(&self, to: &Inputs, s: f64) -> Inputs {
        Inputs {
            flow: self.flow + (to.flow - self.flow) * s,
            opening_a: self.opening_a + (to.opening_a - self.opening_a) * s,
            opening_b: self.opening_b + (to.opening_b - self.opening_b) * s,
            blocked_meshes: self.blocked_meshes + (to.blocked_meshes - self.blocked_meshes) * s,
        }
    }
}

/// Results of an equilibrium (units in the field docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    /// Cod-end node position, m (for a file net: the free node furthest along x).
    pub codend: Vector3<f64>,
    /// Force the net exerts on the opening (sum over fixed nodes of the twine pulls), N.
    pub opening_force: Vector3<f64>,
    /// Total applied load on the free nodes, N (equals `opening_force` at equilibrium).
    pub applied_load: Vector3<f64>,
    /// Largest twine stretch L/l0.
    pub max_stretch: f64,
    /// Largest twine tension, N.
    pub max_tension: f64,
    /// Slack twines (L ≤ l0).
    pub slack_twines: usize,
    /// Total energy Σ l0 W − Σ f·x, J.
    pub energy: f64,
    /// Largest knot x, m.
    pub length: f64,
    /// Largest knot distance from the axis, m.
    pub max_radius: f64,
    /// Largest nodal residual force at this equilibrium, N.
    pub residual: f64,
    /// Mean radius of the catch front (knot row `2(M − n)`), m; 0 without a catch.
    pub catch_front_radius: f64,
}

/// How a solve went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    pub termination: Termination,
    /// Solver iterations, summed over continuation sub-steps (0 when no solve was needed).
    pub iterations: usize,
    /// Final residual, N.
    pub residual: f64,
    pub converged: bool,
    /// Wall time of the solve, s.
    pub seconds: f64,
    /// Sub-steps used (1 without continuation, 0 when skipped).
    pub substeps: usize,
    /// Hessian factorisations (Newton) or gradient evaluations (CG).
    pub factorisations: usize,
    pub gradients: usize,
    /// Times the loads were re-evaluated on a new shape (loads that follow the net; 0 for
    /// dead loads).
    pub load_updates: usize,
    /// Krylov products of the predictor–corrector (each one triangular-solve pair with the kept
    /// factorisation and one Jacobian product).
    pub krylov_products: usize,
    /// Chord steps of the predictor–corrector (each one triangular-solve pair with the kept
    /// factorisation and one residual, no Jacobian product; counted in `iterations`).
    pub chord_steps: usize,
    /// Whether the last solve was of the mirror-symmetric part of the net (`solver.symmetry`).
    pub mirrored: bool,
    /// How many mirror planes the last solve used: 0 (the whole net), 1 (the half symmetric in
    /// z = 0 or y = 0) or 2 (the quarter symmetric in both).
    pub mirror_planes: usize,
    /// Whether the equilibrium was solved at the flow mirrored in the opening's plane (x → −x)
    /// and mirrored back: a cold start at a flow blowing the net back through its opening
    /// (`cold.rs`).
    pub reflected: bool,
}

impl SolveReport {
    /// Whether the solve ended on a Hessian that could not be factorised (singular, or not
    /// positive definite within the largest diagonal shift).
    pub fn factorisation_failed(&self) -> bool {
        self.termination == Termination::FactorisationFailed
    }

    /// A report of no solver work: `converged` as given, zero counts.
    pub(super) fn without_work(termination: Termination, residual: f64, converged: bool) -> Self {
        SolveReport {
            termination,
            iterations: 0,
            residual,
            converged,
            seconds: 0.0,
            substeps: 0,
            factorisations: 0,
            gradients: 0,
            load_updates: 0,
            krylov_products: 0,
            chord_steps: 0,
            mirrored: false,
            mirror_planes: 0,
            reflected: false,
        }
    }
}

/// Why a scene could not be built or moved.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneError {
    Net(NetError),
    Law(LawError),
    Loads(String),
    BadInput(String),
    Config(String),
    /// The solve did not converge; the scene kept its previous equilibrium.
    NotConverged(SolveReport),
    /// The net or a solver workspace would take more than the memory limit; nothing of that
    /// size was allocated.
    Memory(MemoryError),
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Net(e) => write!(f, "{e}"),
            SceneError::Law(e) => write!(f, "{e}"),
            SceneError::Loads(s) => write!(f, "bad loads: {s}"),
            SceneError::BadInput(s) => write!(f, "bad input: {s}"),
            SceneError::Config(s) => write!(f, "bad scene: {s}"),
            SceneError::NotConverged(r) if r.termination == Termination::TimeLimit => write!(
                f,
                "no equilibrium reached: {} after {:.3} s ({} iterations in {} sub-steps), \
                 residual {:.3e} N",
                r.termination, r.seconds, r.iterations, r.substeps, r.residual
            ),
            SceneError::NotConverged(r) => write!(
                f,
                "no equilibrium reached: {} after {} iterations in {} sub-steps, residual {:.3e} N",
                r.termination, r.iterations, r.substeps, r.residual
            ),
            SceneError::Memory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SceneError {}

impl From<NetError> for SceneError {
    fn from(e: NetError) -> Self {
        SceneError::Net(e)
    }
}
