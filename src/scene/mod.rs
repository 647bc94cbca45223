//! One simulation: owns the net, the model, the solver workspace and the last equilibrium;
//! applies inputs, warm-starts, skips what is not needed, computes outputs. No FMI types.
//!
//! Contract: the scene always holds a *good* equilibrium (the last converged one) and the
//! inputs it belongs to. [`Scene::update`] moves to new inputs by a warm-started solve, halving
//! the input change (continuation) when a solve fails; if the target cannot be reached the
//! scene is left exactly as it was and an error says why. Unchanged inputs do no solve.

mod budget;
mod cold;
mod config;
mod continuation;
mod corrector;
mod follower;
mod geometry;
mod initial;
mod jacobian_lu;
mod loads;
mod memory_error;
mod minimisation;
mod objective;
mod opening_mirror;
mod predictor;
mod restore;
mod scene_file;
mod sector;
mod sector_guess;
mod sensitivity;
mod shape;
mod state;
mod symmetry;
mod tangent;
mod turns;
mod twine_flips;
mod twine_kinks;
mod types;

pub use budget::{limit_bytes, MemoryError, MemoryEstimate, NetSize, DEFAULT_MEMORY_LIMIT_MB};
pub use config::{
    CatchSettings, ColdStart, FollowerMethod, Method, NetSource, SceneConfig, SolverSettings,
    StepMethod, Symmetry,
};
pub use geometry::warm_start_guess;
pub use initial::initial_guess;
pub use objective::EnergyObjective;
pub use scene_file::DEFAULT_KNOT_SIDE;
pub use sensitivity::{OutputChange, Sensitivities};
pub use shape::ShapeChange;
pub use state::{SceneState, StateError};
pub use types::{Inputs, Outputs, SceneError, SolveReport};
// What the front ends (the FMU, the CLI) take from the layers below, so that `fmi` depends on
// `scene` alone.
pub use crate::model::{LoadModel, RowShape, TwineLaw};
pub use crate::net::{CodendSpec, MeshType, Opening};
pub use crate::solver::Progress;

use crate::model::{KnotBending, LawError, SlackStiffness, Summary, TotalEnergy};
use crate::net::{Codend, Net};
use crate::solver::{ConjugateGradient, Newton, Termination};
use corrector::WarmStep;
use follower::FollowerWorkspace;
use geometry::NetGeometry;
use loads::SceneLoads;
use nalgebra::Vector3;
use predictor::History;
use std::path::Path;
use std::time::Instant;

/// One simulation of one net.
pub struct Scene {
    settings: SolverSettings,
    loads: SceneLoads,
    geometry: NetGeometry,
    energy: TotalEnergy,
    newton: Option<Newton>,
    cg: Option<ConjugateGradient>,
    /// Newton–Krylov workspace, built when loads that follow the net are first solved.
    follower: Option<FollowerWorkspace>,
    /// The predictor–corrector's workspace and kept factorisation, built on the first warm step.
    warm: Option<WarmStep>,
    /// The same for the displacements the mirror in z = 0 of a symmetric scene reverses: the
    /// tangent in a direction across the plane (`tangent.rs`).
    warm_odd: Option<WarmStep>,
    /// The same for those the mirror in y = 0 reverses.
    warm_odd_y: Option<WarmStep>,
    /// The recent equilibria along the input path (the predictor's).
    history: History,
    /// Scratch: the extrapolated positions before rescaling.
    predicted: Vec<Vector3<f64>>,
    /// Whether a warm step from an equilibrium without history starts from the tangent
    /// prediction whatever the size of the change (set only by the cold route's one step
    /// from the circle to the ellipse, `cold.rs`).
    tangent_for_any_change: bool,
    /// Counts the equilibria the scene has held (each commit and restore is a new one): what a
    /// factorisation formed at an equilibrium is tagged with (`tangent.rs`).
    epoch: u64,
    /// The derivatives of the outputs computed so far at the equilibrium of the epoch they
    /// carry (`sensitivity.rs`): a directional derivative whose columns are there is a product
    /// with them.
    sensitivities: Option<Box<sensitivity::KeptSensitivities>>,
    /// Tolerance of the solve in progress, N (`Scene::step_tolerance`).
    tolerance: f64,
    /// Iterations left to the sub-step in progress (`solver.max_iterations` for corrector and
    /// minimisation together).
    iteration_budget: usize,
    /// Axial stiffness scale of the stiffest twine, `k1 / l0`, N/m (for the rounding floor).
    stiffness: f64,
    /// The last good equilibrium: positions, inputs, outputs.
    state: SceneState,
    /// Scratch: per-node loads, displacements, candidate positions.
    node_loads: Vec<Vector3<f64>>,
    unknowns: Vec<f64>,
    candidate: Vec<Vector3<f64>>,
    /// Scratch: per-node forces of the outputs' pass over the twines.
    nodal: Vec<Vector3<f64>>,
    /// The summary of `candidate` where the last corrector run converged, computed with its
    /// residual force (`correct_once`), for the step's outputs.
    corrected_summary: Option<Summary>,
    last_report: SolveReport,
    /// What the scene's parts take, for the memory limit of the workspaces built on demand.
    memory: MemoryEstimate,
    /// The net's mirror symmetries in z = 0 and y = 0 (in that order) that it has and the
    /// settings allow the use of (`symmetry.rs`), found on the first solve that needs them
    /// (~5 ms on the paper net; a circle whose guess is its equilibrium does not).
    mirrors: Option<Vec<crate::net::Mirror>>,
    /// Wall-clock deadline of the solve under way (`SolverSettings::max_seconds`).
    deadline: Option<std::time::Instant>,
}

impl Scene {
    /// Builds the scene from a config (a relative net file path resolves against `base`) and
    /// computes the first equilibrium from the initial configuration.
    pub fn new(config: &SceneConfig, base: Option<&Path>) -> Result<Self, SceneError> {
        Self::new_with(config, base, &mut |_| {})
    }

    /// As [`Scene::new`], reporting each solver iteration to `progress`.
    pub fn new_with(
        config: &SceneConfig,
        base: Option<&Path>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Self, SceneError> {
        // The solve's time and time budget count from here: the guess is part of the solve.
        let start = Instant::now();
        let mut scene = Self::build(config, base, Some(start))?;
        scene.equilibrate_cold(progress, start)?;
        Ok(scene)
    }

    /// Builds the scene without solving: its state is the initial configuration (not an
    /// equilibrium; `outputs().residual` says how far from one).
    pub fn unsolved(config: &SceneConfig, base: Option<&Path>) -> Result<Self, SceneError> {
        Self::build(config, base, Some(Instant::now()))
    }

    /// Builds the scene within its memory limit, checked before anything that grows with the
    /// net is allocated; its state is the initial guess (its time budget counted from
    /// `guess_start`), or the net's own positions when `guess_start` is `None`.
    fn build(
        config: &SceneConfig,
        base: Option<&Path>,
        guess_start: Option<Instant>,
    ) -> Result<Self, SceneError> {
        config.law.validate().map_err(SceneError::Law)?;
        let k_b = config.opening_stiffness;
        if !(k_b.is_finite() && k_b >= 0.0) {
            return Err(SceneError::Law(LawError(format!(
                "opening stiffness = {k_b} N·m/rad; it must be finite and >= 0"
            ))));
        }
        config.loads.validate().map_err(SceneError::Loads)?;
        config.catch.validate().map_err(SceneError::Loads)?;
        let s = &config.solver;
        if !(s.tolerance.is_finite() && s.tolerance > 0.0) {
            return Err(SceneError::Config(format!(
                "solver tolerance = {} N; it must be finite and > 0",
                s.tolerance
            )));
        }
        if !(s.relative_tolerance.is_finite() && s.relative_tolerance >= 0.0) {
            return Err(SceneError::Config(format!(
                "solver relative tolerance = {}; it must be finite and >= 0",
                s.relative_tolerance
            )));
        }
        budget::check_before_the_net(config)?;
        let geometry = NetGeometry::build(config, base)?;
        let memory = budget::check_the_net(config, &geometry)?;
        let (a, b) = geometry.opening_size();
        let inputs = Inputs {
            flow: Vector3::from(config.flow),
            opening_a: a,
            opening_b: b,
            blocked_meshes: config.catch.blocked_meshes,
        };
        inputs.validate()?;
        let mut loads = SceneLoads::new(config.loads, config.catch);
        loads.check_catch(&geometry, inputs.blocked_meshes)?;
        let catch = loads.catch_at(&geometry, &inputs)?;
        let initial = match guess_start {
            Some(start) => geometry.initial_positions(
                &config.law,
                &config.loads,
                catch.as_ref().map(|(r, p)| (r, *p)),
                inputs.flow,
                budget::deadline(s, start),
            ),
            None => geometry.net().nodes.clone(),
        };
        let net = geometry.net();
        let energy = match geometry.codend() {
            Some(codend) if config.opening_stiffness != 0.0 => {
                let bending = KnotBending::new(net, &codend.corners, config.opening_stiffness)
                    .map_err(|e| SceneError::Law(LawError(e)))?;
                TotalEnergy::with_bending(
                    net,
                    config.law.clone(),
                    SlackStiffness::default(),
                    bending,
                )
            }
            _ => TotalEnergy::new(net, config.law.clone(), SlackStiffness::default()),
        };
        let n = net.nodes.len();
        let mut scene = Scene {
            settings: config.solver,
            loads,
            energy,
            newton: None,
            cg: None,
            follower: None,
            warm: None,
            warm_odd: None,
            warm_odd_y: None,
            history: History::default(),
            predicted: Vec::with_capacity(n),
            tangent_for_any_change: false,
            epoch: 0,
            sensitivities: None,
            tolerance: config.solver.tolerance,
            iteration_budget: config.solver.max_iterations,
            stiffness: config.law.k[0]
                / net
                    .twines
                    .iter()
                    .map(|t| t.rest_length)
                    .fold(f64::INFINITY, f64::min),
            state: SceneState {
                positions: initial,
                inputs,
                outputs: None,
                converged: false,
            },
            node_loads: vec![Vector3::zeros(); n],
            unknowns: Vec::new(),
            candidate: Vec::with_capacity(n),
            nodal: Vec::new(),
            corrected_summary: None,
            geometry,
            last_report: SolveReport::without_work(
                Termination::MaxIterations,
                f64::INFINITY,
                false,
            ),
            memory,
            mirrors: None,
            deadline: None,
        };
        let outputs = scene.outputs_for(&scene.state.positions.clone(), &inputs)?;
        scene.state.outputs = Some(outputs);
        Ok(scene)
    }

    /// The net (topology; positions of the initial configuration).
    pub fn net(&self) -> &Net {
        self.geometry.net()
    }

    /// The generated cod-end, if the net is one.
    pub fn codend(&self) -> Option<&Codend> {
        self.geometry.codend()
    }

    /// The twine law.
    pub fn law(&self) -> &TwineLaw {
        self.energy.law()
    }

    /// Positions of the last equilibrium, m.
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.state.positions
    }

    /// Inputs of the last equilibrium.
    pub fn inputs(&self) -> Inputs {
        self.state.inputs
    }

    /// Outputs of the last equilibrium.
    pub fn outputs(&self) -> &Outputs {
        self.state
            .outputs
            .as_ref()
            .expect("outputs exist from construction on")
    }

    /// Report of the last solve (zero iterations when the last update was skipped).
    pub fn last_report(&self) -> SolveReport {
        self.last_report
    }

    /// What the scene's parts take, estimated from the net's size (before the Cholesky
    /// factors' fill is known), bytes.
    pub fn memory_estimate(&self) -> &MemoryEstimate {
        &self.memory
    }

    /// Solver settings.
    pub fn settings(&self) -> SolverSettings {
        self.settings
    }

    /// Changes the solver settings (method, tolerance, caps) for later solves.
    pub fn set_settings(&mut self, settings: SolverSettings) {
        self.settings = settings;
    }

    /// The tolerance a solve at `inputs` stops at, N: `solver.tolerance`, or, when
    /// `relative_tolerance` is set and smaller, that times the largest nodal load at the last
    /// equilibrium's shape — never below the rounding floor of the residual, 16 ε (k1/l0) times
    /// the net's extent (a knot misplaced by one rounding of its coordinate).
    pub fn step_tolerance(&mut self, inputs: &Inputs) -> Result<f64, SceneError> {
        let absolute = self.settings.tolerance;
        if self.settings.relative_tolerance <= 0.0 {
            return Ok(absolute);
        }
        self.loads.at(
            &self.geometry,
            &self.state.positions,
            inputs,
            &mut self.node_loads,
        )?;
        let largest = self.node_loads.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let extent = self
            .state
            .positions
            .iter()
            .map(|p| p.norm())
            .fold(0.0, f64::max);
        let floor = 16.0 * f64::EPSILON * self.stiffness * extent;
        Ok(absolute
            .min(self.settings.relative_tolerance * largest)
            .max(floor))
    }

    /// A copy of the equilibrium state (positions, inputs, outputs), for save/restore.
    pub fn state(&self) -> &SceneState {
        &self.state
    }

    /// Drops what the solver carries from one solve to the next (the lagged factorisation and
    /// its shift; the symbolic analysis stays), so that the next solve is a function of the
    /// state alone: a master that restores a saved state and steps again gets the original
    /// run's outputs bit for bit. Call it when a state is saved and when one is restored.
    pub fn forget_solver_history(&mut self) {
        if let Some(newton) = self.newton.as_mut() {
            newton.forget_factorisation();
        }
        for warm in [
            self.warm.as_mut(),
            self.warm_odd.as_mut(),
            self.warm_odd_y.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            warm.forget_factorisation();
        }
        self.history.clear();
    }

    /// Restarts the predictor's path at parameter `at` (e.g. the start time of a
    /// co-simulation) from the current equilibrium.
    pub fn start_path_at(&mut self, at: f64) {
        self.history.clear();
        if self.state.converged {
            let slack = self.outputs().slack_twines;
            self.history
                .push(at, self.state.inputs, &self.state.positions, slack);
        }
    }

    /// Moves to new inputs: no work when they equal the current ones; otherwise a warm-started
    /// solve, with continuation. On error the scene is unchanged.
    pub fn update(&mut self, inputs: Inputs) -> Result<SolveReport, SceneError> {
        self.update_with(inputs, &mut |_| {})
    }

    /// As [`Scene::update`], reporting each solver iteration to `progress`.
    pub fn update_with(
        &mut self,
        inputs: Inputs,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<SolveReport, SceneError> {
        let at = self.history.last_at().map_or(1.0, |t| t + 1.0);
        self.update_at(inputs, at, progress)
    }

    /// As [`Scene::update_with`], with the path parameter of the new inputs (the
    /// communication time in a co-simulation; it must grow along the path): the predictor
    /// extrapolates the recent equilibria in it. [`Scene::update`] counts steps instead.
    pub fn update_at(
        &mut self,
        inputs: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<SolveReport, SceneError> {
        inputs.validate()?;
        if inputs == self.state.inputs && self.state.converged {
            self.last_report =
                SolveReport::without_work(Termination::Converged, self.outputs().residual, true);
            return Ok(self.last_report);
        }
        if let Some(result) = self.step_from_rest(inputs, at, progress) {
            return result;
        }
        if let Some(result) = self.step_from_the_mirror_image(inputs, at, progress) {
            return result;
        }
        if let Some(result) = self.step_by_turns(inputs, at, progress) {
            return result;
        }
        self.equilibrate(inputs, at, progress, Instant::now())
    }

    /// Re-solves from the initial configuration (a cold start) at the current inputs.
    pub fn solve_cold(&mut self) -> Result<SolveReport, SceneError> {
        let start = Instant::now();
        let inputs = self.state.inputs;
        let saved = self.state.clone();
        self.guess_at(&inputs, start)?;
        self.history.clear();
        let result = self.equilibrate_cold(&mut |_| {}, start);
        if result.is_err() {
            self.return_to(saved)?;
        }
        result
    }

    /// Outputs of `positions` at `inputs` (recomputes the loads for the summary).
    fn outputs_for(
        &mut self,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
    ) -> Result<Outputs, SceneError> {
        self.loads
            .at(&self.geometry, positions, inputs, &mut self.node_loads)?;
        Ok(self.outputs_under_loads(positions, inputs, None))
    }

    /// Outputs of `positions` at `inputs` with `self.node_loads` the loads there, and their
    /// summary with the residual force (`Summary::compute_with_residual`) when the caller
    /// has them already.
    fn outputs_under_loads(
        &mut self,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        known: Option<(Summary, f64)>,
    ) -> Outputs {
        let net = self.geometry.net();
        let (law, bending) = (self.energy.law(), self.energy.bending());
        let (summary, residual) = known.unwrap_or_else(|| {
            Summary::compute_with_residual(
                net,
                law,
                bending,
                positions,
                &self.node_loads,
                &mut self.nodal,
            )
        });
        let applied_load = self
            .node_loads
            .iter()
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|(f, _)| f)
            .sum();
        let catch_front_radius = self.loads.front_radius(&self.geometry, positions, inputs);
        Outputs {
            codend: positions[self.geometry.codend_node()],
            opening_force: summary.forces.opening_force,
            applied_load,
            max_stretch: summary.forces.max_stretch,
            max_tension: summary.forces.max_tension,
            slack_twines: summary.forces.slack_twines,
            energy: summary.energy,
            length: summary.length,
            max_radius: summary.max_radius,
            residual,
            catch_front_radius,
        }
    }

    /// All loads on every node with the net at `positions` (m) under `inputs`, N: the flow
    /// loads of the scene's model plus the catch pressure; fixed nodes get zero.
    pub fn loads_at(
        &mut self,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        let mut out = vec![Vector3::zeros(); positions.len()];
        self.loads.at(&self.geometry, positions, inputs, &mut out)?;
        Ok(out)
    }

    /// The derivative of [`Scene::loads_at`] in the direction `v` (m per node), N.
    pub fn load_jacobian_product(
        &mut self,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        v: &[Vector3<f64>],
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        let mut out = vec![Vector3::zeros(); positions.len()];
        self.loads
            .add_jacobian_product(&self.geometry, positions, inputs, v, &mut out)?;
        Ok(out)
    }
}
