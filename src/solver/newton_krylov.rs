//! Inexact Newton for a nonlinear system `R(x) = 0` that is not the gradient of anything (the
//! equilibrium under loads that follow the net): each step solves `J δ = −R` by GMRES,
//! preconditioned by whatever the system offers (for nets, the Cholesky factor of the elastic
//! Hessian), to a relative accuracy `forcing`; a backtracking line search on `‖R‖₂` makes each
//! step decrease the residual.

use super::gmres::{Gmres, LinearOperator};
use super::{Evaluations, Progress, Report, Termination};

/// A square nonlinear system with a Jacobian operator.
pub trait NonlinearSystem {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// `r = R(x)`.
    fn residual(&mut self, x: &[f64], r: &mut [f64]);
    /// The stopping measure of a residual vector (for nets: the largest nodal force, N).
    fn measure(&self, r: &[f64]) -> f64;
    /// Linearises at `x`: makes [`NonlinearSystem::jacobian_product`] and
    /// [`NonlinearSystem::precondition`] refer to `J(x)`. An error stops the solve.
    fn linearise(&mut self, x: &[f64]) -> Result<(), String>;
    /// `out = J v`.
    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]);
    /// `v ← M⁻¹ v`, with `M ≈ J`.
    fn precondition(&mut self, v: &mut [f64]);
}

/// Settings of [`NewtonKrylov::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonKrylovParams {
    /// Stop when `measure(R) ≤ tolerance`.
    pub tolerance: f64,
    /// Newton steps at most.
    pub max_iterations: usize,
    /// GMRES relative tolerance per step (inexact Newton's forcing term).
    pub forcing: f64,
    /// GMRES products per step at most.
    pub max_products: usize,
    /// Step halvings at most per line search.
    pub max_backtracks: usize,
    /// A step shorter than this fraction of the Newton step is taken, and then the solve stops
    /// with [`Termination::LineSearchFailed`]: the linearisation is poor here, and the caller
    /// may know a more robust move (the scene: a fixed-point update). 0: never stop for that.
    pub min_step: f64,
}

impl Default for NewtonKrylovParams {
    fn default() -> Self {
        NewtonKrylovParams {
            tolerance: 1e-6,
            max_iterations: 50,
            forcing: 1e-2,
            max_products: 60,
            max_backtracks: 12,
            min_step: 0.0,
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

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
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
    /// per Newton step.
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
        let mut iterations = 0;
        let finish = |termination, iterations, residual, evaluations| Report {
            termination,
            iterations,
            residual,
            value: f64::NAN,
            evaluations,
        };
        loop {
            if !measure.is_finite() {
                return finish(Termination::NonFinite, iterations, measure, evaluations);
            }
            if measure <= params.tolerance {
                return finish(Termination::Converged, iterations, measure, evaluations);
            }
            if iterations >= params.max_iterations {
                return finish(Termination::MaxIterations, iterations, measure, evaluations);
            }
            if system.linearise(x).is_err() {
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
            // An unconverged GMRES still gives a descent direction for ‖R‖² when its residual
            // is below ‖R‖ (GMRES never increases it): try it.
            let r_norm = norm(&self.r);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..=params.max_backtracks {
                for ((t, xi), s) in self.trial.iter_mut().zip(x.iter()).zip(&self.step) {
                    *t = xi + alpha * s;
                }
                system.residual(&self.trial, &mut self.trial_r);
                evaluations.gradients += 1;
                let trial_norm = norm(&self.trial_r);
                // Armijo on ½‖R‖²: the predicted decrease of an exact step is ‖R‖²·α(1 − η).
                if trial_norm.is_finite() && trial_norm <= (1.0 - 1e-4 * alpha) * r_norm {
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                return finish(
                    Termination::LineSearchFailed,
                    iterations,
                    measure,
                    evaluations,
                );
            }
            x.copy_from_slice(&self.trial);
            std::mem::swap(&mut self.r, &mut self.trial_r);
            measure = system.measure(&self.r);
            iterations += 1;
            progress(Progress {
                iteration: iterations,
                value: f64::NAN,
                residual: measure,
                step: alpha,
            });
            if alpha < params.min_step && measure > params.tolerance {
                return finish(
                    Termination::LineSearchFailed,
                    iterations,
                    measure,
                    evaluations,
                );
            }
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
        fn linearise(&mut self, x: &[f64]) -> Result<(), String> {
            self.diagonal = x.iter().map(|v| 3.0 * v * v + 1.0).collect();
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
        // Newton with accurate linear solves: a handful of steps from x = 0 (cubic, |c| ≤ 3).
        assert!(report.iterations <= 12, "{report:?}");
        let mut r = vec![0.0; n];
        system.residual(&x, &mut r);
        // The solver's own stopping rule, re-checked independently.
        assert!(system.measure(&r) <= 1e-12);
    }
}
