//! How a scene moves to new inputs: a predictor–corrector step, split into sub-steps inside the
//! call when it does not converge (internal continuation: the master never sees them), and the
//! full minimisation path (`settle`) where the corrector cannot take even a short step.
//!
//! - **Predictor** (`predictor.rs`): the recent equilibria extrapolated along the input path.
//! - **Corrector** (`corrector.rs`): Newton on the true residual with the exact Jacobian and
//!   a kept Cholesky preconditioner, a few iterations at most.
//! - **Fallback**: the previous method (damped Newton with a line minimisation on the energy;
//!   under loads that follow the net the fixed point and Newton–Krylov of `follower.rs`) from
//!   the rescaled last equilibrium, at the deepest sub-step.
//!
//! Contract: the state is committed only on convergence; on failure the scene is exactly as
//! before the call.

use super::config::StepMethod;
use super::corrector::Equilibrium;
use super::{budget, Inputs, Scene, SceneError, SceneState, SolveReport};
use crate::model::Summary;
use crate::solver::{CorrectorParams, Progress, Termination};
use std::time::Instant;

/// Relative accuracy of the tangent predictor's linear solve: its error is far below the
/// second-order error of the prediction itself.
const PREDICTOR_RTOL: f64 = 1e-6;

impl Scene {
    /// Moves to `target` (path parameter `at`), restoring the last good state on failure. The
    /// solve started at `start`: its time and its time budget count from there.
    pub(super) fn equilibrate(
        &mut self,
        target: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        let saved = self.state.clone();
        let result = self.equilibrate_from_current(target, at, progress, start);
        if result.is_err() {
            // Never leave a half-done equilibrium: back to the last good one.
            self.return_to(saved)?;
        }
        result
    }

    /// Puts the scene back to `saved` (its state, and the opening of its inputs): a new epoch.
    pub(super) fn return_to(&mut self, saved: SceneState) -> Result<(), SceneError> {
        let (a, b) = (saved.inputs.opening_a, saved.inputs.opening_b);
        self.state = saved;
        self.epoch += 1;
        self.geometry.set_opening_size(a, b)?;
        Ok(())
    }

    pub(super) fn equilibrate_from_current(
        &mut self,
        target: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        self.deadline = budget::deadline(&self.settings, start);
        let mut total = SolveReport::without_work(Termination::Converged, f64::INFINITY, false);
        let from_at = self.history.last_at().unwrap_or(at);
        let result = self.reach(target, (from_at, at), 0, &mut total, progress);
        self.deadline = None;
        total.seconds = start.elapsed().as_secs_f64();
        total.converged = result.is_ok();
        self.last_report = total;
        match result {
            Ok(()) => Ok(total),
            Err(SceneError::NotConverged(_)) => Err(SceneError::NotConverged(total)),
            Err(e) => Err(e),
        }
    }

    /// Solves at `target` from the current state; on failure, reaches the midpoint first and
    /// then the target (recursively, up to the continuation depth). `path` is the path
    /// parameter of the current state and of the target.
    fn reach(
        &mut self,
        target: Inputs,
        path: (f64, f64),
        depth: usize,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        let from = self.state.inputs;
        let deepest = depth >= self.settings.max_continuation_depth || from == target;
        match self.solve_once(target, path.1, deepest, total, progress) {
            Ok(()) => Ok(()),
            // Halving helps only when the inputs change: a cold solve has nothing to split; and
            // not once the time budget has run out.
            Err(SceneError::NotConverged(r))
                if !deepest && r.termination != Termination::TimeLimit =>
            {
                let mid = from.lerp(&target, 0.5);
                let mid_at = 0.5 * (path.0 + path.1);
                self.reach(mid, (path.0, mid_at), depth + 1, total, progress)?;
                self.reach(target, (mid_at, path.1), depth + 1, total, progress)
            }
            Err(e) => Err(e),
        }
    }

    /// One solve at `target`: the predictor–corrector from a converged state, and, if that
    /// fails and `fallback` is set (or there is nothing to correct from), the minimisation path
    /// from the rescaled last equilibrium. Commits the state only on convergence.
    fn solve_once(
        &mut self,
        target: Inputs,
        at: f64,
        fallback: bool,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        let from = self.state.inputs;
        self.loads
            .check_catch(&self.geometry, target.blocked_meshes)?;
        self.geometry
            .set_opening_size(target.opening_a, target.opening_b)?;
        self.tolerance = self.step_tolerance(&target)?;
        let last = std::mem::take(&mut self.state.positions);
        // A cold start whose guess is already the equilibrium (the circle's sector guess) needs
        // no solve, and no reduction built for it (~10 ms on the paper net).
        let no_solve = !self.state.converged
            && !self.energy.is_folded()
            && self.meets_the_tolerance(&target, &last);
        if !no_solve {
            self.choose_reduction(&target, &last);
        }
        self.state.positions = last;
        total.mirrored = self.energy.is_folded();
        total.mirror_planes = self.energy.mirror_planes();
        self.iteration_budget = self.settings.max_iterations;
        total.substeps += 1;
        // The corrector takes steps along a path the predictor could extrapolate, and any
        // step of loads that follow the net (the minimisation path is slow there). A jump
        // under dead loads goes straight to the minimisation path, which is built for it.
        let follows = self.loads.follow_the_net(&target);
        // The warm steps' workspace is built on the first warm step; where it does not fit
        // in the memory limit, the step takes the minimisation path (which has its own).
        let order = if self.state.converged
            && self.settings.step_method == StepMethod::PredictorCorrector
            && self.ensure_warm_step().is_ok()
        {
            Some(self.predict(&target, at))
        } else {
            None
        };
        let corrected = match order {
            Some(order) if order > 0 || follows => {
                self.correct(&target, !fallback, total, progress)
            }
            _ => Ok(false),
        };
        // No corrector (no equilibrium to correct from, the minimisation method, or no room
        // for the warm workspace): the minimisation path is the step.
        let minimise = fallback || order.is_none() || order == Some(0) && !follows;
        let corrected_here = matches!(corrected, Ok(true));
        let settled = match corrected {
            Ok(true) => Ok(()),
            Ok(false) if minimise => {
                self.geometry.warm_start(
                    &self.state.positions,
                    (from.opening_a, from.opening_b),
                    &mut self.candidate,
                );
                self.settle(&target, total, progress)
            }
            Ok(false) => Err(SceneError::NotConverged(*total)),
            Err(e) => Err(e),
        };
        if let Err(e) = settled {
            self.geometry
                .set_opening_size(from.opening_a, from.opening_b)?;
            return Err(match e {
                SceneError::NotConverged(_) => SceneError::NotConverged(*total),
                e => e,
            });
        }
        let positions = std::mem::take(&mut self.candidate);
        // A converged corrector leaves the loads at its equilibrium in `self.node_loads`, and
        // the summary and the residual force there (`correct_once`): not computed again.
        let summary = self.corrected_summary.take();
        let outputs = if corrected_here {
            let known = summary.map(|s| (s, total.residual));
            self.outputs_under_loads(&positions, &target, known)
        } else {
            self.outputs_for(&positions, &target)?
        };
        self.history
            .push(at, target, &positions, outputs.slack_twines);
        self.candidate = std::mem::replace(&mut self.state.positions, positions);
        self.state.inputs = target;
        self.state.outputs = Some(outputs);
        self.state.converged = true;
        self.epoch += 1;
        Ok(())
    }

    /// The predicted shape at `target` into `self.candidate`: the history extrapolated (or the
    /// last equilibrium), rescaled in y and z from the opening it belongs to onto the target's
    /// (fading along the net, `NetGeometry::warm_start`), the fixed nodes on the opening. The
    /// rescaling matters: the first twines are stiff, and an opening a few µm off the
    /// extrapolated one is newtons of residual. Returns the extrapolation order (0: the last
    /// equilibrium).
    fn predict(&mut self, target: &Inputs, at: f64) -> usize {
        let mut extrapolated = std::mem::take(&mut self.predicted);
        let (mut order, mut belongs_to) = match self.history.predict(at, target, &mut extrapolated)
        {
            Some(prediction) => prediction,
            None => {
                extrapolated.clear();
                extrapolated.extend_from_slice(&self.state.positions);
                (0, self.state.inputs)
            }
        };
        // Nothing to extrapolate (a first step, a jump, a sub-step): the tangent of the path
        // at the last equilibrium, x + (dx/dp) Δp, a first-order prediction for every input
        // at once (one Krylov solve with a factorisation of that equilibrium, which the
        // corrector then keeps) — under loads that follow the net, and under dead loads for a
        // change the first order can reach; a larger jump under dead loads takes the
        // minimisation path, built for it (the stress tests' 180° turns and starts from still
        // water).
        if order == 0
            && self.state.converged
            && (self.loads.follow_the_net(target)
                || self.tangent_for_any_change
                || within_first_order(&self.state.inputs, target))
        {
            let from = self.state.inputs;
            let change = Inputs {
                flow: target.flow - from.flow,
                opening_a: target.opening_a - from.opening_a,
                opening_b: target.opening_b - from.opening_b,
                blocked_meshes: target.blocked_meshes - from.blocked_meshes,
            };
            if let Ok(dx) = self.tangent_to(&change, PREDICTOR_RTOL) {
                extrapolated.clear();
                extrapolated.extend(self.state.positions.iter().zip(&dx).map(|(x, d)| x + d));
                order = 1;
                belongs_to = *target;
            }
        }
        self.geometry.warm_start(
            &extrapolated,
            (belongs_to.opening_a, belongs_to.opening_b),
            &mut self.candidate,
        );
        self.predicted = extrapolated;
        // The cod-end node holds 2N stiff twines: a rounding-sized inconsistency of the
        // extrapolation there is the largest residual of the prediction (measured on a 50×26
        // net under an opening change: 1e-3 N before, 7e-5 N after).
        if order > 0 {
            let hub = self.geometry.codend_node();
            if self
                .loads
                .at(
                    &self.geometry,
                    &self.candidate,
                    target,
                    &mut self.node_loads,
                )
                .is_ok()
            {
                self.energy
                    .relax_node(&mut self.candidate, hub, self.node_loads[hub]);
            }
        }
        order
    }

    /// The corrector from `self.candidate` at `target`: `Ok(true)` with the equilibrium in
    /// `self.candidate`, `Ok(false)` when it did not converge within its iterations (the
    /// candidate is then the last iterate). With `whole_budget` (nothing else follows it in
    /// the sub-step) it may spend the sub-step's whole iteration budget, else at most the
    /// corrector's own cap (`CorrectorParams::max_iterations`).
    pub(super) fn correct(
        &mut self,
        target: &Inputs,
        whole_budget: bool,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<bool, SceneError> {
        // The corrector measures the residual in displacements from its reference; the report
        // gives it recomputed from absolute positions, which rounds differently (seen: 1.0004e-6
        // N against a 1e-6 N tolerance on morison-ellipse). When the two disagree on
        // convergence, the corrector goes on from the new point to half the tolerance (so it
        // takes at least one more Newton step, which leaves the rounding far below).
        let mut tolerance = self.tolerance;
        for _ in 0..=RESTARTS_ON_ROUNDING {
            if !self.correct_once(target, tolerance, whole_budget, total, progress)? {
                return Ok(false);
            }
            if total.residual <= self.tolerance {
                return Ok(true);
            }
            total.termination = Termination::MaxIterations;
            tolerance *= 0.5;
        }
        Ok(false)
    }

    /// One run of the corrector from `self.candidate` to `tolerance` (N), as `correct`; on
    /// convergence `total.residual` is the true residual there, which may exceed the
    /// tolerance by rounding.
    fn correct_once(
        &mut self,
        target: &Inputs,
        tolerance: f64,
        whole_budget: bool,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<bool, SceneError> {
        self.corrected_summary = None;
        self.ensure_warm_step()?;
        self.allow_lu(target, false);
        let warm = self.warm.as_mut().expect("built above");
        self.energy.set_reference(&self.candidate);
        self.unknowns.clear();
        self.unknowns.resize(self.energy.dim(), 0.0);
        let follows = self.loads.follow_the_net(target);
        if !follows {
            self.loads.at(
                &self.geometry,
                &self.candidate,
                target,
                &mut self.node_loads,
            )?;
            self.energy.set_loads(&self.node_loads);
        }
        let defaults = CorrectorParams::default();
        // With `whole_budget` (no minimisation path after it in this sub-step) the corrector
        // may spend the sub-step's whole iteration budget (`solver.max_iterations`, 200 by
        // default) before the step is split: a corrector still lowering its merit is cheaper
        // to let finish than to restart on sub-steps. Measured on the paper net under Morison
        // drag (towing bench, single changes): a 12° yaw 406 iterations in 5 sub-steps, 15.6 s,
        // with the corrector's own cap of 100, against 125 in one step, 4.8 s, with the budget;
        // the 8° and 10° yaws (84, 99 iterations) and every towing path the same. Otherwise
        // the cap leaves the rest of the budget to the minimisation path.
        let max_iterations = if whole_budget {
            self.iteration_budget
        } else {
            defaults.max_iterations.min(self.iteration_budget)
        };
        let params = CorrectorParams {
            tolerance,
            max_iterations,
            deadline: self.deadline,
            // Under loads that follow the net a residual is a load evaluation and the chord
            // steps cost more than they save (BENCHMARKS.md, *Chord steps with the kept
            // factor*): Newton from the first iteration there.
            chord_contraction: if follows {
                0.0
            } else {
                defaults.chord_contraction
            },
            ..defaults
        };
        let mut system = Equilibrium::new(
            &mut self.energy,
            &mut self.loads,
            &self.geometry,
            target,
            &mut warm.linear,
        );
        let (report, work) = warm
            .corrector
            .solve(&mut system, &mut self.unknowns, &params, |p| progress(p));
        let (evaluations, error) = (system.load_evaluations, system.error.take());
        if let Some(e) = error {
            return Err(e);
        }
        self.iteration_budget -= report.iterations.min(self.iteration_budget);
        total.iterations += report.iterations;
        total.residual = report.residual;
        total.termination = report.termination;
        total.factorisations += report.evaluations.factorisations;
        total.gradients += report.evaluations.gradients;
        total.load_updates += evaluations;
        total.krylov_products += work.products;
        total.chord_steps += work.chord_steps;
        self.energy.positions(&self.unknowns, &mut self.candidate);
        if report.termination.converged() {
            self.loads.at(
                &self.geometry,
                &self.candidate,
                target,
                &mut self.node_loads,
            )?;
            // The outputs' summary from the same pass over the twines as the residual force.
            let (summary, residual) = Summary::compute_with_residual(
                self.geometry.net(),
                self.energy.law(),
                self.energy.bending(),
                &self.candidate,
                &self.node_loads,
                &mut self.nodal,
            );
            total.residual = residual;
            self.corrected_summary = Some(summary);
        }
        Ok(report.termination.converged())
    }
}

/// How many times the corrector goes on when its own measure met the tolerance but the true
/// residual, recomputed from absolute positions, did not (rounding; one is enough when seen).
const RESTARTS_ON_ROUNDING: usize = 2;

/// Whether `to` is a change from `from` the tangent predicts well under dead loads: a speed
/// change of at most 30 %, a turn of the flow of at most 1°, each opening semi-axis within
/// 10 %. Measured from the 50×26 equilibrium: +2 % opening 67 → 28 ms (12 → 2 iterations),
/// +5 % 47 ms (3); but a yaw of 5° or 10° takes 0.5 / 1.5 s through the corrector against
/// 0.12 / 0.22 s on the minimisation path, whose energy line search follows the rotation.
fn within_first_order(from: &Inputs, to: &Inputs) -> bool {
    let (u, v) = (from.flow.norm(), to.flow.norm());
    let turn = from.flow.dot(&to.flow) / (u * v);
    u > 0.0
        && (v - u).abs() <= 0.3 * u
        && turn >= 1f64.to_radians().cos()
        && (to.opening_a - from.opening_a).abs() <= 0.1 * from.opening_a
        && (to.opening_b - from.opening_b).abs() <= 0.1 * from.opening_b
        && to.blocked_meshes == from.blocked_meshes
}
