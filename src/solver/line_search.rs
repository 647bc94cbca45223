//! Line searches along a descent direction `d` from `x`.
//!
//! Near the optimum the energy change of a good step drops below rounding, so a search that
//! checks only the energy stalls. Where the energy change is within rounding, both searches
//! decide by what stays accurate: a step is accepted if it reduces the residual force, or (the
//! CG search) if the trapezoid estimate of the energy change from the directional derivatives,
//! `α (φ'(0) + φ'(α)) / 2`, is a decrease (the approximate Wolfe test of Hager and Zhang).

use super::{dot, Evaluations, Objective};

/// Parameters shared by the line searches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearchParams {
    /// Sufficient-decrease (Armijo) constant.
    pub armijo: f64,
    /// Curvature constant of the CG search: stop when `|φ'(α)| ≤ curvature · |φ'(0)|`.
    pub curvature: f64,
    /// Most trial points per search.
    pub max_trials: usize,
    /// Relative size of an energy change taken as rounding noise (× |value| + 1e-300).
    pub rounding: f64,
}

impl Default for LineSearchParams {
    fn default() -> Self {
        LineSearchParams {
            armijo: 1e-4,
            curvature: 0.1,
            max_trials: 40,
            rounding: 1e-13,
        }
    }
}

/// The line a search runs along: from `x` (with its `value` and `residual`) along the
/// descent direction `direction`, whose slope `φ'(0) = ∇f(x)·direction` is negative.
pub(crate) struct Line<'a> {
    pub x: &'a [f64],
    pub value: f64,
    pub residual: f64,
    pub direction: &'a [f64],
    pub slope: f64,
}

/// Scratch and result of a trial point.
pub(crate) struct Trial<'a> {
    pub x: &'a mut [f64],
    pub grad: &'a mut [f64],
}

/// Outcome of a search: the accepted step and its value and residual (the trial buffers hold
/// its point and gradient).
pub(crate) struct Accepted {
    pub step: f64,
    pub value: f64,
    pub residual: f64,
}

fn evaluate<P: Objective>(
    problem: &mut P,
    x: &[f64],
    d: &[f64],
    alpha: f64,
    trial: &mut Trial<'_>,
    counts: &mut Evaluations,
) -> f64 {
    for ((t, xi), di) in trial.x.iter_mut().zip(x).zip(d) {
        *t = xi + alpha * di;
    }
    counts.values += 1;
    counts.gradients += 1;
    problem.value_gradient(trial.x, trial.grad)
}

/// Backtracking search for Newton: tries `α = 1`, then shrinks by safeguarded quadratic
/// interpolation. Accepts Armijo decrease, or an energy change within rounding with a smaller
/// residual. Returns `None` when no trial is accepted.
pub(crate) fn backtrack<P: Objective>(
    problem: &mut P,
    line: &Line<'_>,
    trial: &mut Trial<'_>,
    params: &LineSearchParams,
    counts: &mut Evaluations,
) -> Option<Accepted> {
    let &Line {
        x,
        value,
        residual,
        direction: d,
        slope,
    } = line;
    let noise = params.rounding * (value + problem.value_offset()).abs().max(1e-300);
    let mut alpha = 1.0;
    for _ in 0..params.max_trials {
        let f = evaluate(problem, x, d, alpha, trial, counts);
        if f.is_finite() {
            let r = problem.residual(trial.grad);
            let armijo = f <= value + params.armijo * alpha * slope;
            let flat_but_better = f <= value + noise && r < residual;
            if armijo || flat_but_better {
                return Some(Accepted {
                    step: alpha,
                    value: f,
                    residual: r,
                });
            }
            // Minimiser of the quadratic through φ(0), φ'(0), φ(α), kept in [0.1α, 0.5α].
            let denom = 2.0 * (f - value - slope * alpha);
            let next = if denom > 0.0 {
                -slope * alpha * alpha / denom
            } else {
                0.5 * alpha
            };
            alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
        } else {
            alpha *= 0.1;
        }
    }
    None
}

/// Approximately exact minimisation along the line (the paper's CG step), first trying the
/// step `first_step`: brackets the minimum, then refines by safeguarded secant steps on `φ'`
/// until `|φ'(α)| ≤ curvature · |φ'(0)|` with sufficient decrease. Falls back to the best
/// decreasing trial (kept in `best`) when trials run out.
pub(crate) fn minimise_along<P: Objective>(
    problem: &mut P,
    line: &Line<'_>,
    first_step: f64,
    trial: &mut Trial<'_>,
    best: &mut Trial<'_>,
    params: &LineSearchParams,
    counts: &mut Evaluations,
) -> Option<Accepted> {
    let &Line {
        x,
        value,
        residual,
        direction: d,
        slope,
    } = line;
    let noise = params.rounding * (value + problem.value_offset()).abs().max(1e-300);
    let (mut lo, mut f_lo, mut s_lo) = (0.0, value, slope);
    let mut hi: Option<(f64, f64, f64)> = None;
    let mut alpha = first_step;
    let mut best_found: Option<Accepted> = None;
    for _ in 0..params.max_trials {
        let f = evaluate(problem, x, d, alpha, trial, counts);
        if !f.is_finite() {
            hi = Some((alpha, f64::INFINITY, f64::INFINITY));
            alpha = 0.5 * (lo + alpha);
            continue;
        }
        let s = dot(trial.grad, d);
        let r = problem.residual(trial.grad);
        let flat = (f - value).abs() <= noise;
        let decrease = f <= value + params.armijo * alpha * slope
            || flat && 0.5 * alpha * (slope + s) <= params.armijo * alpha * slope;
        let flat_but_better = flat && r < residual;
        if decrease || flat_but_better {
            let better = best_found.as_ref().is_none_or(|b| f < b.value);
            if better {
                best.x.copy_from_slice(trial.x);
                best.grad.copy_from_slice(trial.grad);
                best_found = Some(Accepted {
                    step: alpha,
                    value: f,
                    residual: r,
                });
            }
            if s.abs() <= params.curvature * slope.abs() {
                return best_found;
            }
        }
        if !decrease && !flat_but_better || f > f_lo || s > 0.0 {
            hi = Some((alpha, f, s));
        } else {
            lo = alpha;
            f_lo = f;
            s_lo = s;
        }
        alpha = match hi {
            None => 2.0 * alpha.max(lo),
            Some((a_hi, _, s_hi)) => {
                // Secant on φ' between lo and hi, safeguarded into the inner 80 % of the bracket.
                let width = a_hi - lo;
                let guess = if s_hi.is_finite() && s_hi > s_lo {
                    lo - s_lo * width / (s_hi - s_lo)
                } else {
                    lo + 0.5 * width
                };
                guess.clamp(lo + 0.1 * width, a_hi - 0.1 * width)
            }
        };
    }
    best_found
}
