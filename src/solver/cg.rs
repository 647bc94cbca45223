//! The paper's method (Section 3.3): nonlinear conjugate gradients with the Polak–Ribière+
//! coefficient `B = max(gₖᵀ(gₖ − gₖ₋₁) / gₖ₋₁ᵀgₖ₋₁, 0)` and an (approximately) exact line
//! minimisation. The baseline to measure against, not a production path: at the net's
//! stiffness ratio it needs tens of thousands of iterations.

use super::line_search::{minimise_along, Line, LineSearchParams, Trial};
use super::{dot, stop_before_iteration, Evaluations, Objective, Progress, Report, Termination};
use std::collections::VecDeque;
use std::time::Instant;

/// The paper's own stopping rule: the relative energy change between successive iterations,
/// averaged over the last `window` iterations, below `threshold` (paper: 1e-9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperStoppingRule {
    pub window: usize,
    pub threshold: f64,
}

impl Default for PaperStoppingRule {
    fn default() -> Self {
        PaperStoppingRule {
            window: 10,
            threshold: 1e-9,
        }
    }
}

/// Parameters of the conjugate-gradient method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConjugateGradientParams {
    /// Residual at which to stop (problem units).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    pub line_search: LineSearchParams,
    /// Also stop by the paper's energy rule.
    pub paper_rule: Option<PaperStoppingRule>,
    /// Wall-clock deadline, checked before each iteration ([`Termination::TimeLimit`]).
    pub deadline: Option<Instant>,
}

impl Default for ConjugateGradientParams {
    fn default() -> Self {
        ConjugateGradientParams {
            tolerance: 1e-6,
            max_iterations: 100_000,
            line_search: LineSearchParams::default(),
            paper_rule: None,
            deadline: None,
        }
    }
}

/// Workspace of the conjugate-gradient method.
pub struct ConjugateGradient {
    grad: Vec<f64>,
    direction: Vec<f64>,
    trial_x: Vec<f64>,
    trial_grad: Vec<f64>,
    best_x: Vec<f64>,
    best_grad: Vec<f64>,
}

impl ConjugateGradient {
    /// Workspace for `n` unknowns.
    pub fn new(n: usize) -> Self {
        ConjugateGradient {
            grad: vec![0.0; n],
            direction: vec![0.0; n],
            trial_x: vec![0.0; n],
            trial_grad: vec![0.0; n],
            best_x: vec![0.0; n],
            best_grad: vec![0.0; n],
        }
    }

    /// Minimises from `x` (updated in place). `progress` is called once per iteration.
    pub fn minimise<P: Objective>(
        &mut self,
        problem: &mut P,
        x: &mut [f64],
        params: &ConjugateGradientParams,
        mut progress: impl FnMut(Progress),
    ) -> Report {
        assert_eq!(
            x.len(),
            self.grad.len(),
            "CG workspace built for another size"
        );
        let mut counts = Evaluations::default();
        let mut value = problem.value_gradient(x, &mut self.grad);
        counts.values += 1;
        counts.gradients += 1;
        let mut residual = problem.residual(&self.grad);
        for (d, g) in self.direction.iter_mut().zip(&self.grad) {
            *d = -g;
        }
        let mut grad_sq = dot(&self.grad, &self.grad);
        // First step: move the worst node by about one residual-length unit of its own scale.
        let mut step = 1.0 / grad_sq.sqrt().max(f64::MIN_POSITIVE);
        let mut changes: VecDeque<f64> = VecDeque::new();
        let mut iterations = 0;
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
            let mut slope = dot(&self.grad, &self.direction);
            if !(slope < 0.0) {
                for (d, g) in self.direction.iter_mut().zip(&self.grad) {
                    *d = -g;
                }
                slope = -grad_sq;
            }
            let mut trial = Trial {
                x: &mut self.trial_x,
                grad: &mut self.trial_grad,
            };
            let mut best = Trial {
                x: &mut self.best_x,
                grad: &mut self.best_grad,
            };
            let line = Line {
                x,
                value,
                residual,
                direction: &self.direction,
                slope,
            };
            let Some(accepted) = minimise_along(
                problem,
                &line,
                step,
                &mut trial,
                &mut best,
                &params.line_search,
                &mut counts,
            ) else {
                return report(
                    Termination::LineSearchFailed,
                    iterations,
                    residual,
                    value,
                    counts,
                );
            };
            x.copy_from_slice(&self.best_x);
            // Polak–Ribière+: B = max(g_new·(g_new − g_old) / g_old·g_old, 0)
            let new_sq = dot(&self.best_grad, &self.best_grad);
            let cross = dot(&self.best_grad, &self.grad);
            let beta = ((new_sq - cross) / grad_sq).max(0.0);
            self.grad.copy_from_slice(&self.best_grad);
            for (d, g) in self.direction.iter_mut().zip(&self.grad) {
                *d = -g + beta * *d;
            }
            let new_slope = dot(&self.grad, &self.direction);
            // Next first trial: keep the predicted decrease α·φ'(0) of this step.
            step = if new_slope < 0.0 {
                accepted.step * slope / new_slope
            } else {
                accepted.step
            };
            grad_sq = new_sq;
            let old_value = value;
            value = accepted.value;
            residual = accepted.residual;
            progress(Progress {
                iteration: iterations,
                value,
                residual,
                step: accepted.step,
            });
            if let Some(rule) = params.paper_rule {
                let absolute = (value + problem.value_offset())
                    .abs()
                    .max(f64::MIN_POSITIVE);
                changes.push_back((old_value - value).abs() / absolute);
                if changes.len() > rule.window {
                    changes.pop_front();
                }
                if changes.len() == rule.window
                    && changes.iter().sum::<f64>() / (rule.window as f64) < rule.threshold
                {
                    return report(
                        Termination::EnergyStagnation,
                        iterations,
                        residual,
                        value,
                        counts,
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::toy::Chain;
    use crate::solver::{Newton, NewtonParams};

    #[test]
    fn cg_and_newton_find_the_same_minimiser() {
        let n = 100;
        let mut p = Chain::new(n, 2.0);
        let mut x_cg = vec![0.0; n];
        let params = ConjugateGradientParams {
            tolerance: 1e-9,
            max_iterations: 20_000,
            ..Default::default()
        };
        let r = ConjugateGradient::new(n).minimise(&mut p, &mut x_cg, &params, |_| {});
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        let mut x_n = vec![0.0; n];
        let newton_params = NewtonParams {
            tolerance: 1e-12,
            ..Default::default()
        };
        Newton::new(&p)
            .unwrap()
            .minimise(&mut p, &mut x_n, &newton_params, |_| {});
        // Strongly convex (Hessian ≥ 3 c x² + chain, min eigenvalue ≳ 0.1 at the minimiser):
        // |x − x*| ≤ |g| / λ_min ≲ 1e-8 per component.
        for i in 0..n {
            assert!(
                (x_cg[i] - x_n[i]).abs() < 1e-7,
                "{i}: {} vs {}",
                x_cg[i],
                x_n[i]
            );
        }
    }
}
