//! The equilibrium of a scene whose loads follow the net (Morison drag, the catch), where it
//! is no energy minimum: the residual `R(x) = ∇E_el(x) − f(x)` driven to zero by one of three
//! methods (dead loads take the minimisation path of `minimisation.rs` alone):
//!
//! - [`FollowerMethod::Corrector`] (default): the minimiser under the loads frozen at the guess,
//!   then the warm steps' corrector from there (`corrector.rs`: Newton on `R` with the exact
//!   Jacobian, the work line search); where that fails, the `NewtonKrylov` path below.
//! - [`FollowerMethod::NewtonKrylov`] (the default before): inexact Newton on `R` with the
//!   non-symmetric Jacobian `J = H_el − ∂f/∂x`, GMRES preconditioned by the Cholesky factor of
//!   the elastic Hessian `H_el`. Quadratic-ish convergence: the load Jacobian is *not* small
//!   beside the net's sideways stiffness (both scale with U²), so the fixed point below
//!   contracts slowly. When its line search fails (far from equilibrium) one fixed-point
//!   update is made first.
//! - [`FollowerMethod::Picard`]: freeze the loads at the current shape, minimise the energy
//!   under them (warm, to a tolerance relative to the current residual), re-evaluate, repeat.
//!   Kept as the simple, robust baseline of the benchmark.
//!
//! Both stop on the *true* residual — elastic forces minus the loads at the same shape.

use super::budget::{analysis_error, limit_bytes};
use super::config::FollowerMethod;
use super::geometry::NetGeometry;
use super::loads::{LoadJacobian, SceneLoads};
use super::minimisation::add_to;
use super::{Inputs, Scene, SceneError, SolveReport};
use crate::model::TotalEnergy;
use crate::solver::{
    past, NewtonKrylov, NewtonKrylovParams, NonlinearSystem, Progress, ShiftSchedule,
    SparseCholesky, Termination,
};
use nalgebra::Vector3;

/// Inner tolerance of a fixed-point update: this fraction of the current true residual (an
/// inexact update: solving the frozen-load problem further than the loads are right is waste).
const INNER_FORCING: f64 = 0.1;

/// An update must cut the true residual at least this much, or it counts as stalling (the
/// fixed point contracts slowly where the loads turn with the net: yawed flows, ~0.9).
const STALL_RATIO: f64 = 0.99;

/// Updates in a row that may stall before the solve gives up (then continuation halves the
/// input change).
const MAX_STALLS: usize = 3;

/// The fixed point hands over to Newton–Krylov when it has cut the residual by this factor
/// (or stops contracting).
const HAND_OVER: f64 = 0.01;

/// Newton–Krylov attempts per solve, and steps per attempt.
const NEWTON_ATTEMPTS: usize = 2;
const NEWTON_STEPS: usize = 60;

/// The Newton–Krylov workspace of a scene whose loads follow the net (built on first use).
pub(crate) struct FollowerWorkspace {
    linear: FollowerLinear,
    newton: NewtonKrylov,
}

/// The linear algebra of the Newton–Krylov iterations, which the system borrows while the
/// solver (beside it in the workspace) runs.
struct FollowerLinear {
    cholesky: SparseCholesky,
    /// The elastic Hessian with the slack-twine regularisation (factorised: the preconditioner).
    hessian: Vec<f64>,
    /// The elastic Hessian without it (in the Jacobian products: Newton's convergence needs
    /// the true Jacobian; the regularisation would make it linear where twines are slack).
    exact_hessian: Vec<f64>,
    /// The pseudo-time term σ D per unknown.
    scaling: Vec<f64>,
}

impl FollowerWorkspace {
    /// The workspace of `energy`'s pattern; its Cholesky factor may take `allowed` bytes (the
    /// memory limit is `limit` bytes).
    fn new(energy: &TotalEnergy, allowed: usize, limit: u64) -> Result<Self, SceneError> {
        let p = energy.pattern();
        let cholesky =
            SparseCholesky::with_blocks_within(p.dim, &p.col_ptr, &p.row_idx, 3, allowed)
                .map_err(|e| analysis_error("the Newton–Krylov workspace of the net", e, limit))?;
        Ok(FollowerWorkspace {
            linear: FollowerLinear {
                cholesky,
                hessian: vec![0.0; p.row_idx.len()],
                exact_hessian: vec![0.0; p.row_idx.len()],
                scaling: Vec::with_capacity(p.dim),
            },
            newton: NewtonKrylov::new(p.dim),
        })
    }

    /// Bytes of its Cholesky factor (with the fill; see `SparseCholesky::bytes`).
    pub(super) fn factor_bytes(&self) -> usize {
        self.linear.cholesky.bytes()
    }
}

/// `R(z)` of the scene in displacements `z` from the energy's reference, with its Jacobian.
struct Equilibrium<'a> {
    energy: &'a mut TotalEnergy,
    loads: &'a mut SceneLoads,
    geometry: &'a NetGeometry,
    inputs: &'a Inputs,
    workspace: &'a mut FollowerLinear,
    positions: Vec<Vector3<f64>>,
    node_loads: Vec<Vector3<f64>>,
    /// The load Jacobian where the Jacobian was last formed.
    load_jacobian: LoadJacobian,
    load_evaluations: usize,
    error: Option<SceneError>,
}

impl NonlinearSystem for Equilibrium<'_> {
    fn dim(&self) -> usize {
        self.energy.dim()
    }

    fn residual(&mut self, z: &[f64], r: &mut [f64]) {
        self.energy.positions(z, &mut self.positions);
        self.load_evaluations += 1;
        if let Err(e) = self.loads.at(
            self.geometry,
            &self.positions,
            self.inputs,
            &mut self.node_loads,
        ) {
            self.error = Some(e);
            r.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        self.energy.set_loads(&self.node_loads);
        self.energy.value_gradient(z, r);
    }

    fn measure(&self, r: &[f64]) -> f64 {
        self.energy.nodal_force_measure(r)
    }

    fn linearise(&mut self, z: &[f64], shift: f64) -> Result<(), String> {
        let w = &mut *self.workspace;
        let scale = self.energy.slack_scale();
        self.energy.set_slack_scale(0.0);
        self.energy.hessian_values(z, &mut w.exact_hessian);
        self.energy.set_slack_scale(scale);
        self.energy.hessian_values(z, &mut w.hessian);
        self.load_jacobian
            .linearise(self.energy, self.loads, self.geometry, self.inputs, z);
        // Pseudo-time term σ D with D = I: σ in N/m, against the net's softest (sideways,
        // ~T/L) stiffness; the diagonal would be the axial k1/l0, far too stiff a scale.
        w.scaling.clear();
        w.scaling.resize(self.energy.dim(), shift);
        for (&k, &d) in w.cholesky.diagonal_positions().iter().zip(&w.scaling) {
            w.hessian[k] += d;
        }
        // Singular where twines are slack: a growing diagonal shift (a preconditioner only;
        // the Jacobian products stay exact), in place.
        let schedule = ShiftSchedule {
            start: 0.0,
            first: 1e-10,
            growth: 100.0,
            largest: f64::INFINITY,
            tries: 13,
        };
        w.cholesky
            .factorise_shifted(&mut w.hessian, &schedule)
            .result
            .map(|_| ())
            .map_err(|_| "the elastic Hessian could not be factorised".into())
    }

    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]) {
        // Elastic part: the pseudo-time term and the symmetric Hessian from its lower triangle.
        for ((o, d), vi) in out.iter_mut().zip(&self.workspace.scaling).zip(v) {
            *o = d * vi;
        }
        self.energy
            .pattern()
            .add_symmetric_product(&self.workspace.exact_hessian, v, out);
        // Minus the loads' derivative.
        if let Err(e) = self.load_jacobian.subtract_product(
            self.energy,
            self.loads,
            self.geometry,
            self.inputs,
            v,
            out,
        ) {
            self.error = Some(e);
        }
    }

    fn precondition(&mut self, v: &mut [f64]) {
        self.workspace.cholesky.solve_in_place(v);
    }
}

impl Scene {
    /// The equilibrium at `target` under loads that follow the net from the guess in
    /// `self.candidate` (positions, m), its loads in `self.node_loads`, by the method of the
    /// settings (see the module). On success `self.candidate` holds the equilibrium.
    pub(super) fn settle_following(
        &mut self,
        target: &Inputs,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        let mut residual = self.residual_force_of(&self.candidate);
        if residual <= self.tolerance {
            // Already there (the circle's guess): the report says where, not infinity.
            total.residual = residual;
            return Ok(());
        }
        let method = self.settings.follower_method;
        let newton_krylov = method != FollowerMethod::Picard;
        if method == FollowerMethod::Corrector {
            if self.corrector_from_frozen_loads(target, residual, total, progress)? {
                return Ok(());
            }
            // The fixed point goes on from the frozen-load minimiser.
            residual = self.residual_force_of(&self.candidate);
        }
        // The load-update budget is per sub-step: continuation halving gets a fresh one.
        let updates_before = total.load_updates;
        let mut start = residual;
        let mut attempts = 0;
        let mut stalls = 0;
        loop {
            if past(self.deadline) {
                total.termination = Termination::TimeLimit;
                return Err(SceneError::NotConverged(*total));
            }
            // Newton–Krylov once the fixed point has brought the residual down (or stopped
            // contracting): far from the equilibrium the frozen-load minimisation moves the
            // soft modes much further than a Newton step on the non-smooth residual. An
            // attempt that fails hands back to the fixed point, from where it stopped.
            if newton_krylov
                && attempts < NEWTON_ATTEMPTS
                && (residual <= HAND_OVER * start || stalls > 0)
            {
                match self.newton_krylov(target, total, progress)? {
                    // Its measure met the tolerance; the true residual must too (rounding).
                    Termination::Converged if total.residual <= self.tolerance => return Ok(()),
                    Termination::NonFinite => {
                        total.termination = Termination::NonFinite;
                        return Err(SceneError::NotConverged(*total));
                    }
                    Termination::TimeLimit => return Err(SceneError::NotConverged(*total)),
                    _ => {
                        attempts += 1;
                        residual = self.residual_force_of(&self.candidate);
                        start = residual;
                        stalls = 0;
                    }
                }
            }
            self.fixed_point_update(target, residual, total, progress)?;
            let updated = self.residual_force_of(&self.candidate);
            total.residual = updated;
            if !updated.is_finite() {
                total.termination = Termination::NonFinite;
                return Err(SceneError::NotConverged(*total));
            }
            if updated <= self.tolerance {
                return Ok(());
            }
            stalls = if updated > STALL_RATIO * residual {
                stalls + 1
            } else {
                0
            };
            if stalls >= MAX_STALLS + attempts.min(1) * NEWTON_ATTEMPTS
                || total.load_updates - updates_before >= self.settings.max_load_updates
            {
                total.termination = Termination::LoadsNotSettling;
                return Err(SceneError::NotConverged(*total));
            }
            residual = updated;
        }
    }

    /// The first try under loads that follow the net: the minimiser of the energy under the
    /// loads frozen at the guess (a dead-load solve, which moves the soft modes far and
    /// cheaply), then the warm steps' corrector from there — Newton on the true residual with
    /// the exact non-symmetric Jacobian, its work line search and slack-twine regularisation
    /// (`scene/corrector.rs`). `Ok(true)` with the equilibrium in `self.candidate`; otherwise
    /// `self.candidate` is that minimiser again, for the fixed point and Newton–Krylov below.
    /// Measured cold, `codend solve`: morison-ellipse (paper net) 14.0 → 3.5 s; the 50×26
    /// ellipse under Morison 1.5 → 0.5 s, yawed 5° and 10° (which failed) 0.8 and 1.5 s.
    fn corrector_from_frozen_loads(
        &mut self,
        target: &Inputs,
        residual: f64,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<bool, SceneError> {
        self.fixed_point_update(target, residual, total, progress)?;
        // Where its workspace does not fit the memory limit, the fixed point alone.
        if self.iteration_budget == 0 || self.ensure_warm_step().is_err() {
            return Ok(false);
        }
        let minimiser = self.candidate.clone();
        if self.correct(target, false, total, progress)? {
            return Ok(true);
        }
        self.candidate = minimiser;
        self.candidate_loads(target)?;
        Ok(false)
    }

    /// One update of the fixed point from `self.candidate`, whose true residual is `residual`
    /// (N): the minimiser under its loads frozen (to a tenth of that residual), and the loads
    /// of `target` on the new shape in `self.node_loads`.
    fn fixed_point_update(
        &mut self,
        target: &Inputs,
        residual: f64,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        let inner = (INNER_FORCING * residual).max(self.tolerance);
        self.freeze_loads_and_minimise(inner, total, progress)?;
        self.candidate_loads(target)?;
        total.load_updates += 1;
        Ok(())
    }

    /// Newton–Krylov on the true residual from `self.candidate`; `self.candidate` becomes the
    /// last accepted point. Returns how it stopped; `self.node_loads` are the loads there.
    fn newton_krylov(
        &mut self,
        target: &Inputs,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Termination, SceneError> {
        if self.follower.is_none() {
            let limit = limit_bytes(self.settings.memory_limit_mb);
            let allowed = self.memory.follower_allowance(limit, self.workspaces());
            let what = "the Newton–Krylov workspace of the net";
            self.memory.room_for_factor(what, allowed, limit)?;
            self.follower = Some(FollowerWorkspace::new(&self.energy, allowed, limit)?);
        }
        self.energy.set_reference(&self.candidate);
        self.unknowns.clear();
        self.unknowns.resize(self.energy.dim(), 0.0);
        let n = self.candidate.len();
        let params = NewtonKrylovParams {
            tolerance: self.tolerance,
            max_iterations: self.iteration_budget.min(NEWTON_STEPS),
            deadline: self.deadline,
            ..Default::default()
        };
        let follower = self.follower.as_mut().expect("built above");
        let mut system = Equilibrium {
            energy: &mut self.energy,
            loads: &mut self.loads,
            geometry: &self.geometry,
            inputs: target,
            workspace: &mut follower.linear,
            positions: Vec::with_capacity(n),
            node_loads: vec![Vector3::zeros(); n],
            load_jacobian: LoadJacobian::new(n),
            load_evaluations: 0,
            error: None,
        };
        let report = follower
            .newton
            .solve(&mut system, &mut self.unknowns, &params, |p| progress(p));
        let (evaluations, error) = (system.load_evaluations, system.error.take());
        if let Some(e) = error {
            return Err(e);
        }
        add_to(total, &report);
        total.load_updates += evaluations;
        self.energy.positions(&self.unknowns, &mut self.candidate);
        self.candidate_loads(target)?;
        if report.termination.converged() {
            // The solver's measure is this residual, recomputed from absolute positions.
            total.residual = self.residual_force_of(&self.candidate);
        }
        Ok(report.termination)
    }
}
