//! Generic minimisers over small capability traits (argmin's problem/solver split): a problem
//! gives its value and gradient ([`Objective`]) and, for Newton, its sparse Hessian
//! ([`SparseHessian`]). Solvers know nothing about nets; they are tested on toy functions.
//!
//! Stopping rule: the problem's stationarity measure of the gradient ([`Objective::residual`],
//! for nets the largest nodal residual force in N) at or below the tolerance, with an
//! iteration cap. Every result says why it stopped and counts the evaluations.
//!
//! For systems that are not gradients (loads that follow the net) there is an inexact
//! Newton–Krylov solver ([`NewtonKrylov`] over [`NonlinearSystem`], GMRES inside).

mod block_gmres;
mod cg;
mod cholesky;
mod corrector;
mod gmres;
mod line_search;
mod low_rank;
mod newton;
mod newton_krylov;
mod pcg;
mod shifted;
mod supernodal_factor;
mod supernodal_lu;
mod supernodal_solve;

pub use block_gmres::{BlockGmres, BlockOperator, BlockReport};
pub use cg::{ConjugateGradient, ConjugateGradientParams, PaperStoppingRule};
pub use cholesky::{
    CholeskyError, Precision, SparseCholesky, Variant, DEFAULT_VARIANT, MAX_COLUMNS,
};
pub use corrector::{Corrector, CorrectorParams, CorrectorWork, FactoredSystem};
pub use gmres::{Gmres, GmresReport, LinearOperator};
pub use line_search::LineSearchParams;
pub use low_rank::LowRankCorrection;
pub use newton::{Newton, NewtonParams};
pub use newton_krylov::{NewtonKrylov, NewtonKrylovParams, NonlinearSystem};
pub use pcg::{KrylovReport, Pcg};
pub use shifted::{ShiftSchedule, Shifted};

use std::fmt;
use std::time::Instant;

/// The Euclidean inner product.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The Euclidean norm.
#[inline]
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Whether a solver's optional wall-clock `deadline` has passed.
pub(crate) fn past(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

/// The stopping checks every iterative solver here makes before an iteration, in this order:
/// a non-finite value or residual (`finite` false), the tolerance met (`residual ≤
/// tolerance`), the iteration cap (`iterations` done so far), the wall-clock `deadline`.
/// `None`: go on iterating.
pub(crate) fn stop_before_iteration(
    finite: bool,
    residual: f64,
    tolerance: f64,
    iterations: usize,
    max_iterations: usize,
    deadline: Option<Instant>,
) -> Option<Termination> {
    if !finite {
        Some(Termination::NonFinite)
    } else if residual <= tolerance {
        Some(Termination::Converged)
    } else if iterations >= max_iterations {
        Some(Termination::MaxIterations)
    } else if past(deadline) {
        Some(Termination::TimeLimit)
    } else {
        None
    }
}

/// A function to minimise: value and gradient.
pub trait Objective {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// Value at `x`.
    fn value(&mut self, x: &[f64]) -> f64;
    /// Value at `x`, and the gradient into `grad`.
    fn value_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
    /// Stationarity measure of a gradient, in the problem's units; the stopping rule compares
    /// it with the tolerance. Default: the largest absolute component.
    fn residual(&self, grad: &[f64]) -> f64 {
        grad.iter().fold(0.0, |m, g| m.max(g.abs()))
    }
    /// A constant added to [`Objective::value`] to give the absolute value (for relative
    /// changes, as in the paper's stopping rule). Default 0.
    fn value_offset(&self) -> f64 {
        0.0
    }
}

/// A sparse symmetric Hessian with a fixed pattern: the lower triangle in compressed columns.
pub trait SparseHessian: Objective {
    /// Column starts (`dim + 1`) and row indices (sorted per column) of the lower triangle.
    fn hessian_pattern(&self) -> (&[usize], &[usize]);
    /// Hessian values at `x` in pattern order.
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]);
    /// Scale in (0, 1] of any regularisation the Hessian carries where the true one is
    /// singular; Newton lowers it when its steps come out too short. Default: no-op.
    fn set_regularisation(&mut self, _scale: f64) {}
}

/// Why a minimiser stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// The residual reached the tolerance.
    Converged,
    /// The iteration cap was hit first.
    MaxIterations,
    /// The paper's rule (relative energy change averaged over past iterations) was met.
    EnergyStagnation,
    /// No step along the search direction decreased the energy or the residual.
    LineSearchFailed,
    /// The Hessian could not be factorised even with a diagonal shift.
    FactorisationFailed,
    /// A NaN or infinity appeared in the value or gradient.
    NonFinite,
    /// Set by callers that iterate on the problem itself (the scene's loads that follow the
    /// net): that outer iteration stopped reducing the residual or hit its cap.
    LoadsNotSettling,
    /// The wall-clock deadline passed (checked once per iteration, so a solve overruns it by
    /// at most one iteration).
    TimeLimit,
}

impl Termination {
    /// Whether the tolerance was met.
    pub fn converged(self) -> bool {
        self == Termination::Converged
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Termination::Converged => "converged",
            Termination::MaxIterations => "iteration cap reached",
            Termination::EnergyStagnation => "energy change below the paper's threshold",
            Termination::LineSearchFailed => "line search found no decrease",
            Termination::FactorisationFailed => "Hessian factorisation failed",
            Termination::NonFinite => "non-finite value or gradient",
            Termination::LoadsNotSettling => "the loads that follow the net did not settle",
            Termination::TimeLimit => "the wall-clock time budget ran out",
        })
    }
}

/// Evaluation counts (argmin-style, for honest benchmarks).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Evaluations {
    pub values: usize,
    pub gradients: usize,
    pub hessians: usize,
    pub factorisations: usize,
}

/// Result of a minimisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    pub termination: Termination,
    /// Iterations done (Newton steps or CG directions).
    pub iterations: usize,
    /// Final residual (problem units; N for nets).
    pub residual: f64,
    /// Final value (without offset).
    pub value: f64,
    pub evaluations: Evaluations,
}

impl Report {
    /// The report of a run that stopped for `termination` (the value is NaN for solvers of
    /// systems without a potential).
    pub(crate) fn new(
        termination: Termination,
        iterations: usize,
        residual: f64,
        value: f64,
        evaluations: Evaluations,
    ) -> Report {
        Report {
            termination,
            iterations,
            residual,
            value,
            evaluations,
        }
    }
}

/// One iteration's progress, for a logger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub iteration: usize,
    pub value: f64,
    pub residual: f64,
    pub step: f64,
}

#[cfg(test)]
pub(crate) mod toy {
    //! Toy problems for the solver tests.
    use super::*;

    /// Separable convex quartic plus a coupling chain: f = Σ c_i x_i⁴/4 + ½ Σ a (x_i − x_{i+1})²
    /// − Σ b_i x_i, a tridiagonal Hessian, unique minimiser.
    pub struct Chain {
        pub c: Vec<f64>,
        pub a: f64,
        pub b: Vec<f64>,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
    }

    impl Chain {
        pub fn new(n: usize, a: f64) -> Self {
            let c = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
            let b = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
            let mut col_ptr = vec![0];
            let mut row_idx = Vec::new();
            for j in 0..n {
                row_idx.push(j);
                if j + 1 < n {
                    row_idx.push(j + 1);
                }
                col_ptr.push(row_idx.len());
            }
            Chain {
                c,
                a,
                b,
                col_ptr,
                row_idx,
            }
        }
    }

    impl Objective for Chain {
        fn dim(&self) -> usize {
            self.c.len()
        }
        fn value(&mut self, x: &[f64]) -> f64 {
            let mut g = vec![0.0; x.len()];
            self.value_gradient(x, &mut g)
        }
        fn value_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
            let n = x.len();
            let mut f = 0.0;
            for i in 0..n {
                f += self.c[i] * x[i].powi(4) / 4.0 - self.b[i] * x[i];
                g[i] = self.c[i] * x[i].powi(3) - self.b[i];
            }
            for i in 0..n - 1 {
                let d = x[i] - x[i + 1];
                f += 0.5 * self.a * d * d;
                g[i] += self.a * d;
                g[i + 1] -= self.a * d;
            }
            f
        }
    }

    impl SparseHessian for Chain {
        fn hessian_pattern(&self) -> (&[usize], &[usize]) {
            (&self.col_ptr, &self.row_idx)
        }
        fn hessian_values(&mut self, x: &[f64], v: &mut [f64]) {
            let n = x.len();
            for j in 0..n {
                let p = self.col_ptr[j];
                let mut diag = 3.0 * self.c[j] * x[j] * x[j];
                if j > 0 {
                    diag += self.a;
                }
                if j + 1 < n {
                    diag += self.a;
                    v[p + 1] = -self.a;
                }
                v[p] = diag;
            }
        }
    }
}
