//! Inexact Newton for a nonlinear system `R(x) = 0` that is not the gradient of anything (the
//! equilibrium under loads that follow the net), globalised by pseudo-transient continuation
//! (Ψtc; Kelley & Keyes 1998): each step solves `(J + σ D) δ = −R` by GMRES, preconditioned
//! by whatever the system offers (for nets: the Cholesky factor of the regularised elastic
//! Hessian plus `σ D`), with `D` the system's positive diagonal scaling. The pseudo-time shift
//! `σ` follows the residual (switched evolution relaxation: `σ ← σ ‖R_new‖/‖R_old‖`), so far
//! from the solution the steps are short and damped like a gradient flow, and near it `σ → 0`
//! and the steps are Newton's. A step that makes `‖R‖₂` grow by more than a factor is
//! rejected and `σ` raised.

use super::gmres::{Gmres, LinearOperator};
use super::{norm, stop_before_iteration, Evaluations, Progress, Report, Termination};
use std::time::Instant;

/// A square nonlinear system with a Jacobian operator.
pub trait NonlinearSystem {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// `r = R(x)`.
    fn residual(&mut self, x: &[f64], r: &mut [f64]);
    /// The stopping measure of a residual vector (for nets: the largest nodal force, N).
    fn measure(&self, r: &[f64]) -> f64;
    /// Linearises at `x` with pseudo-time shift `shift` (σ ≥ 0): makes
    /// [`NonlinearSystem::jacobian_product`] apply `J(x) + σ D` and
    /// [`NonlinearSystem::precondition`] approximate its inverse. An error stops the solve.
    fn linearise(&mut self, x: &[f64], shift: f64) -> Result<(), String>;
    /// `out = (J + σ D) v`.
    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]);
    /// `v ← M⁻¹ v`, with `M ≈ J + σ D`.
    fn precondition(&mut self, v: &mut [f64]);
}

/// Settings of [`NewtonKrylov::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonKrylovParams {
    /// Stop when `measure(R) ≤ tolerance`.
    pub tolerance: f64,
    /// Accepted steps at most.
    pub max_iterations: usize,
    /// GMRES relative tolerance per step (inexact Newton's forcing term).
    pub forcing: f64,
    /// GMRES products per step at most.
    pub max_products: usize,
    /// First pseudo-time shift σ (relative to the scaling `D`); 0 starts as plain Newton.
    pub initial_shift: f64,
    /// Below this the shift is set to 0 (Newton's quadratic end game).
    pub smallest_shift: f64,
    /// A step is rejected when it multiplies `‖R‖₂` by more than this.
    pub max_growth: f64,
    /// Rejected steps in a row at most before the solve gives up.
    pub max_rejections: usize,
    /// Wall-clock deadline, checked before each linearisation ([`Termination::TimeLimit`]).
    pub deadline: Option<Instant>,
}

impl Default for NewtonKrylovParams {
    fn default() -> Self {
        NewtonKrylovParams {
            tolerance: 1e-6,
            max_iterations: 200,
            forcing: 1e-2,
            max_products: 60,
            initial_shift: 1.0,
            smallest_shift: 1e-8,
            max_growth: 2.0,
            max_rejections: 12,
            deadline: None,
        }
    }
}

/// Workspace of the inexact Newton method.
pub struct NewtonKrylov {
    gmres: Gmres,
    r: Vec<f64>,
    rhs: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    trial_r: Vec<f64>,
    /// GMRES products of the last solve.
    pub products: usize,
}

/// The system seen as GMRES's linear operator.
struct Linearised<'a, S: NonlinearSystem>(&'a mut S);

impl<S: NonlinearSystem> LinearOperator for Linearised<'_, S> {
    fn apply(&mut self, v: &[f64], out: &mut [f64]) {
        self.0.jacobian_product(v, out)
    }
    fn precondition(&mut self, v: &mut [f64]) {
        self.0.precondition(v)
    }
}

impl NewtonKrylov {
    /// Workspace for `dim` unknowns (GMRES restart 30).
    pub fn new(dim: usize) -> Self {
        NewtonKrylov {
            gmres: Gmres::new(dim, 30),
            r: vec![0.0; dim],
            rhs: vec![0.0; dim],
            step: vec![0.0; dim],
            trial: vec![0.0; dim],
            trial_r: vec![0.0; dim],
            products: 0,
        }
    }

    /// Solves from `x` (updated in place to the last accepted point). `progress` is called once
    /// per accepted step (`step` is the shift σ used).
    pub fn solve<S: NonlinearSystem>(
        &mut self,
        system: &mut S,
        x: &mut [f64],
        params: &NewtonKrylovParams,
        mut progress: impl FnMut(Progress),
    ) -> Report {
        let mut evaluations = Evaluations::default();
        self.products = 0;
        system.residual(x, &mut self.r);
        evaluations.gradients += 1;
        let mut measure = system.measure(&self.r);
        let mut r_norm = norm(&self.r);
        let mut shift = params.initial_shift;
        let mut iterations = 0;
        let mut rejections = 0;
        let finish = |termination, iterations, residual, evaluations| {
            Report::new(termination, iterations, residual, f64::NAN, evaluations)
        };
        loop {
            if let Some(stop) = stop_before_iteration(
                measure.is_finite(),
                measure,
                params.tolerance,
                iterations,
                params.max_iterations,
                params.deadline,
            ) {
                return finish(stop, iterations, measure, evaluations);
            }
            if system.linearise(x, shift).is_err() {
                return finish(
                    Termination::FactorisationFailed,
                    iterations,
                    measure,
                    evaluations,
                );
            }
            evaluations.factorisations += 1;
            for (b, r) in self.rhs.iter_mut().zip(&self.r) {
                *b = -r;
            }
            let linear = self.gmres.solve(
                &mut Linearised(system),
                &self.rhs,
                &mut self.step,
                params.forcing,
                params.max_products,
            );
            self.products += linear.products;
            for ((t, xi), s) in self.trial.iter_mut().zip(x.iter()).zip(&self.step) {
                *t = xi + s;
            }
            system.residual(&self.trial, &mut self.trial_r);
            evaluations.gradients += 1;
            let trial_norm = norm(&self.trial_r);
            if !(trial_norm.is_finite() && trial_norm <= params.max_growth * r_norm) {
                // Too long a step for this shift: a shorter pseudo-time step.
                rejections += 1;
                if rejections > params.max_rejections {
                    return finish(
                        Termination::LineSearchFailed,
                        iterations,
                        measure,
                        evaluations,
                    );
                }
                shift = (shift * 10.0).max(params.initial_shift);
                continue;
            }
            rejections = 0;
            // Switched evolution relaxation, at least halving the shift after a decrease (plain
            // SER lingers at a large shift while the residual falls slowly).
            let ratio = trial_norm / r_norm;
            shift *= if ratio < 1.0 { ratio.min(0.5) } else { ratio };
            if shift < params.smallest_shift {
                shift = 0.0;
            }
            x.copy_from_slice(&self.trial);
            std::mem::swap(&mut self.r, &mut self.trial_r);
            r_norm = trial_norm;
            measure = system.measure(&self.r);
            iterations += 1;
            progress(Progress {
                iteration: iterations,
                value: f64::NAN,
                residual: measure,
                step: shift,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `R_i(x) = x_i³ + x_i − c_i + 0.3 x_{i+1} − 0.2 x_{i−1}` (non-symmetric coupling), with
    /// the diagonal of the Jacobian as preconditioner.
    struct Cubic {
        c: Vec<f64>,
        diagonal: Vec<f64>,
    }

    impl NonlinearSystem for Cubic {
        fn dim(&self) -> usize {
            self.c.len()
        }
        fn residual(&mut self, x: &[f64], r: &mut [f64]) {
            let n = x.len();
            for i in 0..n {
                let next = if i + 1 < n { x[i + 1] } else { 0.0 };
                let prev = if i > 0 { x[i - 1] } else { 0.0 };
                r[i] = x[i].powi(3) + x[i] - self.c[i] + 0.3 * next - 0.2 * prev;
            }
        }
        fn measure(&self, r: &[f64]) -> f64 {
            r.iter().fold(0.0, |m, v| m.max(v.abs()))
        }
        fn linearise(&mut self, x: &[f64], shift: f64) -> Result<(), String> {
            // D = identity.
            self.diagonal = x.iter().map(|v| 3.0 * v * v + 1.0 + shift).collect();
            Ok(())
        }
        fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]) {
            let n = v.len();
            for i in 0..n {
                let next = if i + 1 < n { v[i + 1] } else { 0.0 };
                let prev = if i > 0 { v[i - 1] } else { 0.0 };
                out[i] = self.diagonal[i] * v[i] + 0.3 * next - 0.2 * prev;
            }
        }
        fn precondition(&mut self, v: &mut [f64]) {
            for (x, d) in v.iter_mut().zip(&self.diagonal) {
                *x /= d;
            }
        }
    }

    #[test]
    fn converges_fast_on_a_non_symmetric_system() {
        let n = 40;
        let mut system = Cubic {
            c: (0..n).map(|i| 3.0 * (i as f64 * 0.5).sin()).collect(),
            diagonal: Vec::new(),
        };
        let mut x = vec![0.0; n];
        let params = NewtonKrylovParams {
            tolerance: 1e-12,
            forcing: 1e-6,
            ..Default::default()
        };
        let report = NewtonKrylov::new(n).solve(&mut system, &mut x, &params, |_| {});
        assert!(report.termination.converged(), "{report:?}");
        // Ψtc from σ = 1e-2 hands over to Newton within a few steps: a handful from x = 0
        // (cubic, |c| ≤ 3), with accurate linear solves.
        assert!(report.iterations <= 15, "{report:?}");
        let mut r = vec![0.0; n];
        system.residual(&x, &mut r);
        // The solver's own stopping rule, re-checked independently.
        assert!(system.measure(&r) <= 1e-12);
    }
}
