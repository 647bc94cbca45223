//! Damped Newton with the exact sparse Hessian and a sparse Cholesky.
//!
//! The symbolic factorisation is done once, when the solver is built for a pattern; each
//! iteration assembles the Hessian values, factorises them numerically and solves, all in
//! preallocated storage. If the Hessian is not positive definite (slack twines leave it
//! singular), a diagonal shift is added, grown until the factorisation succeeds, and shrunk
//! again on the next iteration, so it vanishes near a regular solution.

use super::cholesky::{CholeskyError, SparseCholesky};
use super::line_search::{backtrack, minimise_along, Line, LineSearchParams, Trial};
use super::shifted::ShiftSchedule;
use super::{stop_before_iteration, Evaluations, Progress, Report, SparseHessian, Termination};
use std::time::Instant;

/// Smallest regularisation scale Newton asks for: far below any stiffness that matters, above
/// the point where the shift of a failed factorisation would have to take over every step.
const MIN_REGULARISATION: f64 = 1e-8;

/// Newton's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonParams {
    /// Residual at which to stop (problem units; N for nets).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    pub line_search: LineSearchParams,
    /// First diagonal shift tried after a failed factorisation, relative to the largest
    /// diagonal entry.
    pub initial_shift: f64,
    /// When the full step is not accepted, minimise along the Newton direction (a few cheap
    /// gradient evaluations) instead of backtracking to the first acceptable point.
    pub minimise_along_direction: bool,
    /// Lagged factorisation: start from the factorisation left by the previous call (or
    /// iteration) and take chord steps with it as long as each cuts the residual by at least
    /// `lagged_contraction`; refactorise otherwise. A warm start after a small input change then
    /// costs triangular solves instead of factorisations.
    pub reuse_factorisation: bool,
    /// Residual ratio a chord step must reach to keep the old factorisation.
    pub lagged_contraction: f64,
    /// Wall-clock deadline, checked before each iteration ([`Termination::TimeLimit`]).
    pub deadline: Option<Instant>,
}

impl Default for NewtonParams {
    fn default() -> Self {
        NewtonParams {
            tolerance: 1e-6,
            max_iterations: 200,
            line_search: LineSearchParams::default(),
            initial_shift: 1e-10,
            minimise_along_direction: true,
            reuse_factorisation: true,
            lagged_contraction: 0.2,
            deadline: None,
        }
    }
}

/// Newton's workspace for one Hessian pattern; reuse it across solves of the same topology.
pub struct Newton {
    cholesky: SparseCholesky,
    hessian: Vec<f64>,
    grad: Vec<f64>,
    step: Vec<f64>,
    trial_x: Vec<f64>,
    trial_grad: Vec<f64>,
    best_x: Vec<f64>,
    best_grad: Vec<f64>,
    /// Shift that worked last, relative to the largest diagonal entry (0: none needed).
    shift: f64,
}

impl Newton {
    /// Symbolic analysis of the problem's Hessian pattern.
    pub fn new<P: SparseHessian>(problem: &P) -> Result<Self, CholeskyError> {
        Self::within(problem, usize::MAX)
    }

    /// As [`Newton::new`], refusing ([`CholeskyError::TooLarge`]) a workspace of more than
    /// `allowed_bytes`: its vectors and Hessian values are counted first, the factor from its
    /// symbolic analysis, each before it is allocated.
    pub fn within<P: SparseHessian>(
        problem: &P,
        allowed_bytes: usize,
    ) -> Result<Self, CholeskyError> {
        let n = problem.dim();
        let (col_ptr, row_idx) = problem.hessian_pattern();
        let own = Self::vector_bytes(n, row_idx.len());
        let too_large = |factor: usize| CholeskyError::TooLarge {
            needed_bytes: own.saturating_add(factor),
            allowed_bytes,
        };
        if own > allowed_bytes {
            return Err(too_large(0));
        }
        let cholesky =
            SparseCholesky::with_blocks_within(n, col_ptr, row_idx, 1, allowed_bytes - own)
                .map_err(|e| match e {
                    CholeskyError::TooLarge { needed_bytes, .. } => too_large(needed_bytes),
                    e => e,
                })?;
        Ok(Newton {
            hessian: vec![0.0; row_idx.len()],
            cholesky,
            grad: vec![0.0; n],
            step: vec![0.0; n],
            trial_x: vec![0.0; n],
            trial_grad: vec![0.0; n],
            best_x: vec![0.0; n],
            best_grad: vec![0.0; n],
            shift: 0.0,
        })
    }

    /// Bytes of the Hessian values and the six vectors of `dim` unknowns.
    fn vector_bytes(dim: usize, entries: usize) -> usize {
        entries
            .saturating_add(dim.saturating_mul(6))
            .saturating_mul(std::mem::size_of::<f64>())
    }

    /// Bytes this workspace holds (vectors, Hessian values, the factor and its workspace).
    pub fn bytes(&self) -> usize {
        Self::vector_bytes(self.dim(), self.hessian.len()).saturating_add(self.cholesky.bytes())
    }

    /// Number of unknowns this workspace was built for.
    pub fn dim(&self) -> usize {
        self.grad.len()
    }

    /// Forgets what carries over from one call to the next (the lagged factorisation and the
    /// diagonal shift), keeping the symbolic analysis: the next call depends on its start alone.
    pub fn forget_factorisation(&mut self) {
        self.cholesky.invalidate();
        self.shift = 0.0;
    }

    /// Gradient at the last point reached by [`Newton::minimise`].
    pub fn gradient(&self) -> &[f64] {
        &self.grad
    }

    /// Minimises from `x` (updated in place to the last accepted point). `progress` is called
    /// once per iteration (for a logger).
    pub fn minimise<P: SparseHessian>(
        &mut self,
        problem: &mut P,
        x: &mut [f64],
        params: &NewtonParams,
        mut progress: impl FnMut(Progress),
    ) -> Report {
        assert_eq!(
            x.len(),
            self.dim(),
            "Newton workspace built for another size"
        );
        let mut counts = Evaluations::default();
        let mut value = problem.value_gradient(x, &mut self.grad);
        counts.values += 1;
        counts.gradients += 1;
        let mut residual = problem.residual(&self.grad);
        let mut iterations = 0;
        // A chord step (with a factorisation of an earlier point) is tried only when one exists.
        let mut chord = params.reuse_factorisation && self.cholesky.is_factorised();
        // Regularisation scale: lowered when full steps are too short (the regularisation
        // dominates), raised back when steps must be cut (far from the solution).
        let mut regularisation = 1.0;
        problem.set_regularisation(regularisation);
        let report = Report::new;
        loop {
            if let Some(stop) = stop_before_iteration(
                value.is_finite() && residual.is_finite(),
                residual,
                params.tolerance,
                iterations,
                params.max_iterations,
                params.deadline,
            ) {
                return report(stop, iterations, residual, value, counts);
            }
            iterations += 1;

            let chord_step = chord;
            if !chord_step {
                problem.hessian_values(x, &mut self.hessian);
                counts.hessians += 1;
                if self.factorise_shifted(params, &mut counts).is_err() {
                    return report(
                        Termination::FactorisationFailed,
                        iterations,
                        residual,
                        value,
                        counts,
                    );
                }
            }
            for (s, g) in self.step.iter_mut().zip(&self.grad) {
                *s = -g;
            }
            self.cholesky.solve_in_place(&mut self.step);
            let mut slope: f64 = self.step.iter().zip(&self.grad).map(|(s, g)| s * g).sum();
            if !(slope < 0.0) {
                // Rounding made the step useless: fall back to steepest descent.
                for (s, g) in self.step.iter_mut().zip(&self.grad) {
                    *s = -g;
                }
                slope = -self.grad.iter().map(|g| g * g).sum::<f64>();
            }
            let mut trial = Trial {
                x: &mut self.trial_x,
                grad: &mut self.trial_grad,
            };
            let line = Line {
                x,
                value,
                residual,
                direction: &self.step,
                slope,
            };
            let accepted = if params.minimise_along_direction {
                let mut best = Trial {
                    x: &mut self.best_x,
                    grad: &mut self.best_grad,
                };
                let found = minimise_along(
                    problem,
                    &line,
                    1.0,
                    &mut trial,
                    &mut best,
                    &params.line_search,
                    &mut counts,
                );
                if found.is_some() {
                    self.trial_x.copy_from_slice(&self.best_x);
                    self.trial_grad.copy_from_slice(&self.best_grad);
                }
                found
            } else {
                backtrack(problem, &line, &mut trial, &params.line_search, &mut counts)
            };
            let Some(accepted) = accepted else {
                if chord_step {
                    // The old factorisation gave a useless direction: refactorise and retry.
                    chord = false;
                    continue;
                }
                return report(
                    Termination::LineSearchFailed,
                    iterations,
                    residual,
                    value,
                    counts,
                );
            };
            x.copy_from_slice(&self.trial_x);
            self.grad.copy_from_slice(&self.trial_grad);
            value = accepted.value;
            if accepted.step > 1.5 {
                regularisation = (regularisation * 0.1).max(MIN_REGULARISATION);
            } else if accepted.step < 0.5 {
                regularisation = (regularisation * 10.0).min(1.0);
            }
            problem.set_regularisation(regularisation);
            // Keep the factorisation while it contracts the residual fast enough.
            chord = params.reuse_factorisation
                && accepted.residual <= params.lagged_contraction * residual;
            residual = accepted.residual;
            progress(Progress {
                iteration: iterations,
                value,
                residual,
                step: accepted.step,
            });
        }
    }

    /// Factorises the assembled Hessian, adding a growing diagonal shift if it is not
    /// positive definite. The shift that worked is remembered and tried ten times smaller next.
    fn factorise_shifted(
        &mut self,
        params: &NewtonParams,
        counts: &mut Evaluations,
    ) -> Result<(), CholeskyError> {
        let remembered = self.shift * 0.1;
        let schedule = ShiftSchedule {
            start: if remembered < params.initial_shift {
                0.0
            } else {
                remembered
            },
            first: params.initial_shift,
            growth: 10.0,
            largest: f64::INFINITY,
            tries: 40,
        };
        let shifted = self
            .cholesky
            .factorise_shifted(&mut self.hessian, &schedule);
        counts.factorisations += shifted.factorisations;
        self.shift = shifted.result?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::toy::Chain;
    use crate::solver::Objective;

    #[test]
    fn newton_converges_quadratically_on_a_convex_chain() {
        let mut p = Chain::new(300, 50.0);
        let mut newton = Newton::new(&p).unwrap();
        let mut x = vec![0.0; 300];
        // Pure Newton (no lagged factorisation, whose chord steps converge only linearly).
        let params = NewtonParams {
            tolerance: 1e-10,
            reuse_factorisation: false,
            ..Default::default()
        };
        let mut residuals = Vec::new();
        let r = newton.minimise(&mut p, &mut x, &params, |pr| residuals.push(pr.residual));
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        assert!(r.iterations < 40, "{r:?}");
        let mut g = vec![0.0; 300];
        p.value_gradient(&x, &mut g);
        assert!(p.residual(&g) <= 1e-10);
        // quadratic convergence at the end: the last ratio r_k / r_{k-1}^2 is bounded
        let n = residuals.len();
        assert!(residuals[n - 1] < residuals[n - 2] * residuals[n - 2] * 1e3 + 1e-12);
    }

    #[test]
    fn lagged_factorisation_reaches_the_same_minimiser_with_fewer_factorisations() {
        let n = 300;
        let tight = NewtonParams {
            tolerance: 1e-10,
            reuse_factorisation: false,
            ..Default::default()
        };
        let mut p = Chain::new(n, 50.0);
        let mut x_pure = vec![0.0; n];
        let pure = Newton::new(&p)
            .unwrap()
            .minimise(&mut p, &mut x_pure, &tight, |_| {});
        let lagged_params = NewtonParams {
            reuse_factorisation: true,
            ..tight
        };
        let mut x_lag = vec![0.0; n];
        let lagged = Newton::new(&p)
            .unwrap()
            .minimise(&mut p, &mut x_lag, &lagged_params, |_| {});
        assert_eq!(lagged.termination, Termination::Converged, "{lagged:?}");
        assert!(lagged.evaluations.factorisations <= pure.evaluations.factorisations);
        // Both stop at residual ≤ 1e-10; the coupling a = 50 keeps the Hessian well conditioned
        // at the minimiser, so the two stopping points agree to ~1e-10.
        for i in 0..n {
            assert!((x_pure[i] - x_lag[i]).abs() < 1e-9, "{i}");
        }
    }

    #[test]
    fn newton_handles_a_singular_start() {
        // At x = 0 the quartic terms have zero curvature and with a = 0 the Hessian is zero:
        // the diagonal shift must take over.
        let mut p = Chain::new(20, 0.0);
        let mut newton = Newton::new(&p).unwrap();
        let mut x = vec![0.0; 20];
        let r = newton.minimise(&mut p, &mut x, &NewtonParams::default(), |_| {});
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        assert!(r.evaluations.factorisations > r.evaluations.hessians);
    }
}
