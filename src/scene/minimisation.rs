//! The minimisation path: the energy under loads frozen at the candidate's shape, minimised
//! by Newton (or the paper's CG, `solver.method`). Under dead loads it is the equilibrium
//! itself — a jump the predictor cannot follow, a cold start, the fallback of a failed warm
//! step —; under loads that follow the net it is the inner solve of the fixed point and the
//! first stage of the cold corrector (`follower.rs`).
//!
//! The set-up protocol of a minimisation, written once here: the energy's reference is the
//! candidate, its loads are `self.node_loads`, the unknowns (displacements from the reference)
//! start at zero; the minimiser is written back into the candidate.

use super::budget;
use super::{EnergyObjective, Inputs, Method, Scene, SceneError, SolveReport, SolverSettings};
use crate::model::largest_residual_force;
use crate::solver::{
    ConjugateGradient, ConjugateGradientParams, Evaluations, Newton, NewtonParams, Objective,
    Progress, Report, Termination,
};
use nalgebra::Vector3;

impl Scene {
    /// The equilibrium at `target` from the guess in `self.candidate` (positions, m) by the
    /// minimisation path; under loads that follow the net, by `settle_following`. On success
    /// `self.candidate` holds the equilibrium.
    pub(super) fn settle(
        &mut self,
        target: &Inputs,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        self.candidate_loads(target)?;
        if self.loads.follow_the_net(target) {
            return self.settle_following(target, total, progress);
        }
        self.freeze_loads_and_minimise(self.tolerance, total, progress)
    }

    /// Sets `self.node_loads` to the loads of `target` on `self.candidate`.
    pub(super) fn candidate_loads(&mut self, target: &Inputs) -> Result<(), SceneError> {
        self.loads.at(
            &self.geometry,
            &self.candidate,
            target,
            &mut self.node_loads,
        )
    }

    /// `model::largest_residual_force` of `positions` (m per node) under `self.node_loads`, N:
    /// the residual the report gives, from absolute positions.
    pub(super) fn residual_force_of(&self, positions: &[Vector3<f64>]) -> f64 {
        largest_residual_force(
            self.geometry.net(),
            self.energy.law(),
            self.energy.bending(),
            positions,
            &self.node_loads,
        )
    }

    /// Minimises the energy with the loads frozen at `self.node_loads` from `self.candidate`
    /// to `tolerance` (N); `self.candidate` becomes the minimiser.
    pub(super) fn freeze_loads_and_minimise(
        &mut self,
        tolerance: f64,
        total: &mut SolveReport,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<(), SceneError> {
        self.energy.set_reference(&self.candidate);
        self.energy.set_loads(&self.node_loads);
        self.unknowns.clear();
        self.unknowns.resize(self.energy.dim(), 0.0);
        let report = self.minimise(tolerance, progress)?;
        add_to(total, &report);
        if !report.termination.converged() {
            return Err(SceneError::NotConverged(*total));
        }
        self.energy.positions(&self.unknowns, &mut self.candidate);
        Ok(())
    }

    /// Minimises the energy as `freeze_loads_and_minimise` sets it up, from `self.unknowns`, to
    /// `tolerance` (N).
    fn minimise(
        &mut self,
        tolerance: f64,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Report, SceneError> {
        let s = SolverSettings {
            tolerance,
            ..self.settings
        };
        let mut objective = EnergyObjective(&self.energy);
        Ok(match s.method {
            Method::Newton => {
                if self.newton.is_none() {
                    // The symbolic analysis (~20 ms on the paper net) is wasted on a start that
                    // already meets the tolerance (the circle's sector guess): check first.
                    let mut grad = vec![0.0; objective.dim()];
                    let value = objective.value_gradient(&self.unknowns, &mut grad);
                    let residual = objective.residual(&grad);
                    let converged = value.is_finite() && residual <= s.tolerance;
                    // Out of time: no analysis either; the solve reports it (0 iterations).
                    if converged || crate::solver::past(self.deadline) {
                        return Ok(Report {
                            termination: if converged {
                                Termination::Converged
                            } else {
                                Termination::TimeLimit
                            },
                            iterations: 0,
                            residual,
                            value,
                            evaluations: Evaluations {
                                values: 1,
                                gradients: 1,
                                ..Default::default()
                            },
                        });
                    }
                    let limit = budget::limit_bytes(s.memory_limit_mb);
                    let allowed = self.memory.newton_allowance(limit, self.workspaces());
                    let what = "the Newton workspace of the net";
                    self.memory.room_for_factor(what, allowed, limit)?;
                    self.newton = Some(
                        Newton::within(&objective, allowed)
                            .map_err(|e| budget::analysis_error(what, e, limit))?,
                    );
                }
                let params = NewtonParams {
                    tolerance: s.tolerance,
                    max_iterations: self.iteration_budget,
                    deadline: self.deadline,
                    ..Default::default()
                };
                let newton = self.newton.as_mut().expect("built above");
                newton.minimise(&mut objective, &mut self.unknowns, &params, progress)
            }
            Method::Cg => {
                let cg = self
                    .cg
                    .get_or_insert_with(|| ConjugateGradient::new(objective.dim()));
                let params = ConjugateGradientParams {
                    tolerance: s.tolerance,
                    max_iterations: s.max_iterations,
                    deadline: self.deadline,
                    ..Default::default()
                };
                cg.minimise(&mut objective, &mut self.unknowns, &params, progress)
            }
        })
    }
}

/// Adds a solver report's counts to the step's report.
pub(super) fn add_to(total: &mut SolveReport, report: &Report) {
    total.iterations += report.iterations;
    total.residual = report.residual;
    total.termination = report.termination;
    total.factorisations += report.evaluations.factorisations;
    total.gradients += report.evaluations.gradients;
}
