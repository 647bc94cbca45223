//! The corrector of a predictor–corrector step: inexact Newton on a square system `R(x) = 0`
//! with the exact Jacobian applied matrix-free and a preconditioner factorisation that the
//! system keeps from one call to the next (a *lagged* factorisation: refactorised only when the
//! Krylov solves it preconditions stop converging fast).
//!
//! Each iteration solves `J δ = −R` by preconditioned CG (symmetric `J`: dead loads, the
//! elastic Hessian) or GMRES (loads that follow the net) to a relative accuracy η (the forcing
//! term, Eisenstat–Walker's choice 1 — the relative error of the last step's linear model —,
//! with an absolute floor at a tenth of the tolerance), then
//! accepts the step by a sufficient decrease of `‖R‖₂` or of the merit `φ(α) = ∫₀^α R·δ`
//! (the potential where there is one — the energy under dead loads —, else the work of `R`
//! along the step by Simpson's rule), backtracking by quadratic interpolation of `φ` otherwise:
//! the residual alone forces tiny steps where the soft modes swing (a yawed net), the merit
//! does not. A full step the residual refuses is first solved again on the system's model of
//! the pieces it lands in, where the system has one ([`FactoredSystem::refine_model`]: twines
//! stretched past their rest length). With a good
//! predictor the step is small and one to three iterations with the old factor reach the
//! tolerance; a step it cannot take within its iteration cap, or whose line search fails, is
//! the caller's to split.
//!
//! Before a Newton iteration it tries a *chord step* `δ = −M⁻¹ R` with the kept factorisation
//! `M` alone (no linearisation, no Jacobian product), kept while each cuts `‖R‖₂` by the
//! contraction asked: near the factorisation's point (a warm step right after one) that is the
//! cheapest way down; where the factor has aged (the net has swung since) the first chord
//! step that does not contract hands over to Newton, and the next calls skip it until the
//! factorisation is renewed.

use super::gmres::{Gmres, LinearOperator};
use super::pcg::Pcg;
use super::{norm, stop_before_iteration, Evaluations, Progress, Report, Termination};

/// A square nonlinear system with its Jacobian and a kept preconditioner factorisation.
pub trait FactoredSystem {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// `r = R(x)`; when `R` is the gradient of a potential, its value at `x` (the line
    /// search's merit; otherwise the work of `R` along the step is integrated by Simpson).
    fn residual(&mut self, x: &[f64], r: &mut [f64]) -> Option<f64>;
    /// The stopping measure of a residual vector (for nets: the largest nodal force, N).
    fn measure(&self, r: &[f64]) -> f64;
    /// Whether the Jacobian is symmetric (CG) or not (GMRES).
    fn symmetric(&self) -> bool;
    /// Makes [`FactoredSystem::jacobian_product`] apply `J(x)`, with any regularisation the
    /// system has where `J` is singular scaled by `regularisation` ∈ [0, 1] (0: exact).
    fn linearise(&mut self, x: &[f64], regularisation: f64);
    /// `out = J v` at the point of the last [`FactoredSystem::linearise`].
    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]);
    /// After a Newton step from `x` to `trial` is solved for `rhs` (= −R(x)): a system whose
    /// residual is only piecewise smooth may put its linear model on the pieces `trial` lands
    /// in, adding to `rhs` and to its Jacobian products; true when it did (the corrector then
    /// solves again), false when the model already is on them. Default: smooth, false.
    fn refine_model(&mut self, _x: &[f64], _trial: &[f64], _rhs: &mut [f64]) -> bool {
        false
    }
    /// Whether a factorisation is kept (from this call or an earlier one).
    fn factorised(&self) -> bool;
    /// Factorises the preconditioner at the point of the last [`FactoredSystem::linearise`].
    fn refactorise(&mut self) -> Result<(), String>;
    /// `v ← M⁻¹ v` with the kept factorisation.
    fn precondition(&mut self, v: &mut [f64]);
}

/// Calls that renew the kept factorisation before their first solve after one whose first
/// solve found it aged (`CorrectorParams::renew_first_products`); the call after them tries
/// the kept factorisation again.
const RENEW_FIRST_CALLS: usize = 3;

/// `(1 + √5)/2`, the exponent of Eisenstat–Walker's safeguard for choice 1.
const GOLDEN: f64 = 1.618_033_988_749_895;

/// Times a Newton iteration whose full step is refused may put the system's linear model on
/// the pieces the step lands in and solve again ([`FactoredSystem::refine_model`]) before it
/// backtracks. Measured on the towing bench (BENCHMARKS.md, *The twines' kinks in the Newton
/// model*): 2 and 4 the same work on the paper net's Morison towing (59.7 / 58.4 Krylov
/// products, 2.23 / 2.21 factorisations a step); refining every Newton step, not only those
/// refused, cost more products than it saved (65 against 42 a step there).
const MODEL_REFINEMENTS: usize = 2;

/// Default [`CorrectorParams::chord_contraction`]. A chord step costs a preconditioner solve
/// and a residual, a Newton iteration a linearisation (the Hessian's assembly: about a solve
/// on the paper net) and two to four products: at a contraction of 0.3 the chord steps are
/// cheaper while they last. Measured on the towing bench's dead-load rows against no chord
/// steps (BENCHMARKS.md, *Chord steps with the kept factor*): paper net 10 Hz 26 → 20 ms,
/// 100 Hz 8.5 → 7.4 ms, 50×26 100 Hz 2.5 → 1.6 ms.
const CHORD_CONTRACTION: f64 = 0.3;

/// Settings of [`Corrector::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorrectorParams {
    /// Stop when `measure(R) ≤ tolerance`.
    pub tolerance: f64,
    /// Newton iterations at most. A corrector that still lowers its merit goes on rather than
    /// hand a shorter input step back to the caller: under loads that follow the net a
    /// shorter step is no easier (measured on the 50×26 net under Morison drag: a 10° yaw in
    /// one step converges in 81 iterations, 1.3 s; cut into sub-steps after 8 iterations or 3
    /// damped steps it failed after 20 sub-steps and 7 s, and a 5° yaw took 3.6 s against
    /// 0.8 s). The line search's own failure still ends the run early. The scene's warm steps
    /// pass their whole iteration budget (`solver.max_iterations`) instead of this default.
    pub max_iterations: usize,
    /// Largest forcing term η (relative accuracy of a linear solve).
    pub max_forcing: f64,
    /// Krylov products per linear solve at most.
    pub max_products: usize,
    /// A solve that needs more products than this with a kept factorisation asks for a new one
    /// before the next solve (the kept one has aged). A fresh single-precision factor needs one
    /// or two; 4 against 8 measured on the towing bench (same session, BENCHMARKS.md): paper
    /// net 10 Hz 39 → 33 ms, Morison 439 → 389 ms, 50×26 Morison 41 → 35 ms; 2 was faster
    /// still on the paper net but slower on the 50×26 net (dead loads 5.8 → 7.1 ms).
    pub stale_products: usize,
    /// A call whose first solve needs more than this many products with the factorisation
    /// kept from the call before renews it before the first solve of the next
    /// `RENEW_FIRST_CALLS` calls (a step along a path ages it as the last one did). Measured in
    /// instructions (callgrind, BENCHMARKS.md, *Renewing the kept factorisation at the start of
    /// a step*), the warm steps of the paper net's and the 50×26 net's towing paths, against
    /// never: 5 gave −3.8 % and −2.8 % under the paper loads at 10 Hz, −5.5 % for the 50×26 net
    /// under Morison drag, and left the paper net's 100 Hz steps as they were (their aged first
    /// solves take at most 5 products); 4 gained more at 10 Hz (−4 to −9 %) but cost 8 % at
    /// 100 Hz; 8 gained less.
    pub renew_first_products: usize,
    /// Step halvings at most per iteration.
    pub max_halvings: usize,
    /// Regularisation scale of the first linearisation (see [`FactoredSystem::linearise`]);
    /// a cut step raises it (tenfold, at least to 1e-3, at most 1), a full one lowers it a
    /// hundredfold, so the last iterations are exact Newton.
    pub initial_regularisation: f64,
    /// Wall-clock deadline: an iteration that would start after it ends the run with
    /// `Termination::TimeLimit`.
    pub deadline: Option<std::time::Instant>,
    /// Chord steps `δ = −M⁻¹ R` with the kept factorisation `M` (no linearisation, no Krylov
    /// product: one preconditioner solve and one residual each) are taken first while each
    /// cuts `‖R‖₂` to at most this fraction; the first that does not hands over to Newton
    /// (discarded). 0: no chord steps.
    pub chord_contraction: f64,
}

impl Default for CorrectorParams {
    fn default() -> Self {
        CorrectorParams {
            tolerance: 1e-6,
            max_iterations: 100,
            max_forcing: 1e-2,
            max_products: 40,
            stale_products: 4,
            renew_first_products: 5,
            max_halvings: 4,
            initial_regularisation: 0.0,
            deadline: None,
            chord_contraction: CHORD_CONTRACTION,
        }
    }
}

/// What a corrector run did, beyond the [`Report`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CorrectorWork {
    /// Krylov products (each one preconditioner solve and one Jacobian product).
    pub products: usize,
    /// Chord steps tried (each one preconditioner solve and one residual; counted in the
    /// report's iterations).
    pub chord_steps: usize,
    /// Whether the kept factorisation should be renewed before the next call.
    pub stale: bool,
}

/// Workspace of the corrector for one dimension.
pub struct Corrector {
    cg: Pcg,
    gmres: Gmres,
    r: Vec<f64>,
    rhs: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    trial_r: Vec<f64>,
    /// Scratch for the Simpson midpoint of the work merit.
    mid: Vec<f64>,
    mid_r: Vec<f64>,
    /// The kept factorisation is too old: renew it before the next linear solve.
    stale: bool,
    /// Calls left that renew the kept factorisation before their first linear solve: set when
    /// a call's first solve found the factorisation kept from the call before aged (a step
    /// along a path ages it as much as the last one did).
    renew_first: usize,
    /// Whether the last chord step with the kept factorisation contracted (a call tries one
    /// first only then, or after a new factorisation).
    chord_contracts: bool,
    /// `‖b − J δ‖₂` of the last linear solve.
    linear_residual: f64,
}

/// The system seen as a Krylov method's linear operator.
struct Linearised<'a, S: FactoredSystem>(&'a mut S);

impl<S: FactoredSystem> LinearOperator for Linearised<'_, S> {
    fn apply(&mut self, v: &[f64], out: &mut [f64]) {
        self.0.jacobian_product(v, out)
    }
    fn precondition(&mut self, v: &mut [f64]) {
        self.0.precondition(v)
    }
}

impl Corrector {
    /// Workspace for `dim` unknowns (GMRES restart 20).
    pub fn new(dim: usize) -> Self {
        Corrector {
            cg: Pcg::new(dim),
            gmres: Gmres::new(dim, 20),
            r: vec![0.0; dim],
            rhs: vec![0.0; dim],
            step: vec![0.0; dim],
            trial: vec![0.0; dim],
            trial_r: vec![0.0; dim],
            mid: vec![0.0; dim],
            mid_r: vec![0.0; dim],
            stale: false,
            renew_first: 0,
            chord_contracts: true,
            linear_residual: f64::NAN,
        }
    }

    /// Asks for a new factorisation before the next linear solve.
    pub fn mark_stale(&mut self) {
        self.stale = true;
    }

    /// Forgets what the earlier calls learnt of the kept factorisation's age (with the
    /// factorisation itself: the next calls then depend on their inputs alone).
    pub fn forget(&mut self) {
        self.stale = false;
        self.renew_first = 0;
        self.chord_contracts = true;
    }

    /// Solves from `x` (updated in place to the last accepted point). `progress` is called once
    /// per accepted step (`step` is the step length taken, 1 for a full Newton step).
    pub fn solve<S: FactoredSystem>(
        &mut self,
        system: &mut S,
        x: &mut [f64],
        params: &CorrectorParams,
        mut progress: impl FnMut(Progress),
    ) -> (Report, CorrectorWork) {
        let mut evaluations = Evaluations::default();
        let mut work = CorrectorWork::default();
        let mut potential = system.residual(x, &mut self.r);
        evaluations.gradients += 1;
        let mut measure = system.measure(&self.r);
        let mut r_norm = norm(&self.r);
        let mut previous_norm = f64::NAN;
        let mut forcing = params.max_forcing;
        let mut regularisation = params.initial_regularisation;
        let mut iterations = 0;
        // ‖R‖₂ the linear model of the last Newton step predicted at the accepted point (NaN
        // after a chord step, which has none): Eisenstat–Walker's choice 1 measures the
        // model's error by it.
        let mut predicted_norm = f64::NAN;
        let chord_allowed = params.chord_contraction > 0.0;
        let mut chord = chord_allowed && self.chord_contracts;
        // Whether `self.step` holds `M⁻¹(−R)` at the current point with the kept factor (a
        // discarded chord step): the Newton solve's first preconditioned residual.
        let mut preconditioned_rhs;
        if self.renew_first > 0 {
            self.renew_first -= 1;
            self.stale = true;
        }
        let finish = |termination, iterations, residual, evaluations, work: CorrectorWork| {
            (
                Report::new(termination, iterations, residual, f64::NAN, evaluations),
                work,
            )
        };
        'newton: loop {
            work.stale = self.stale;
            if let Some(stop) = stop_before_iteration(
                measure.is_finite() && r_norm.is_finite(),
                measure,
                params.tolerance,
                iterations,
                params.max_iterations,
                params.deadline,
            ) {
                return finish(stop, iterations, measure, evaluations, work);
            }
            iterations += 1;
            preconditioned_rhs = false;
            if chord && !self.stale && system.factorised() {
                // A chord step with the kept factorisation: δ = −M⁻¹ R.
                work.chord_steps += 1;
                for (s, r) in self.step.iter_mut().zip(&self.r) {
                    *s = -r;
                }
                system.precondition(&mut self.step);
                for ((t, xi), s) in self.trial.iter_mut().zip(x.iter()).zip(&self.step) {
                    *t = xi + s;
                }
                let trial_potential = system.residual(&self.trial, &mut self.trial_r);
                evaluations.gradients += 1;
                let trial_norm = norm(&self.trial_r);
                // One that does not contract is discarded: kept where it merely lowered ‖R‖₂,
                // the Newton iterations after it took longer (BENCHMARKS.md, *Chord steps*).
                chord = trial_norm.is_finite() && trial_norm <= params.chord_contraction * r_norm;
                self.chord_contracts = chord;
                preconditioned_rhs = !chord;
                if chord {
                    potential = trial_potential;
                    predicted_norm = f64::NAN;
                    previous_norm = r_norm;
                    r_norm = trial_norm;
                    measure = self.take_trial(system, x);
                    progress(accepted(iterations, measure, 1.0));
                    continue 'newton;
                }
            }
            system.linearise(x, regularisation);
            evaluations.hessians += 1;
            let mut fresh = false;
            if self.stale || !system.factorised() {
                if system.refactorise().is_err() {
                    return finish(
                        Termination::FactorisationFailed,
                        iterations,
                        measure,
                        evaluations,
                        work,
                    );
                }
                evaluations.factorisations += 1;
                self.stale = false;
                fresh = true;
                chord = chord_allowed;
                self.chord_contracts = true;
                preconditioned_rhs = false;
            }
            // Eisenstat–Walker choice 1: the forcing term is the relative error of the last
            // step's linear model, |‖R_k‖ − ‖R_{k−1} + J δ‖| / ‖R_{k−1}‖ (safeguarded by the last
            // one to the power (1 + √5)/2): where the twines' kinks or the loads' turn make
            // the model poor a tighter linear solve buys nothing. Against choice 2 (γ = 0.9,
            // exponent 2, which assumes the quadratic convergence the kinks break), measured
            // in instructions (BENCHMARKS.md, *The twines' kinks in the Newton model*): the
            // 50×26 net's Morison towing −5.1 %, its turn ±30° −5.2 %. Choice 2 stays where
            // there is no model to measure (after a chord step).
            if previous_norm.is_finite() && predicted_norm.is_finite() {
                let eta = (r_norm - predicted_norm).abs() / previous_norm;
                let safeguard = forcing.powf(GOLDEN);
                forcing = eta.max(if safeguard > 0.1 { safeguard } else { 0.0 });
                forcing = forcing.min(params.max_forcing);
            } else if previous_norm.is_finite() {
                let ratio = r_norm / previous_norm;
                let safeguard = 0.9 * forcing * forcing;
                forcing = (0.9 * ratio * ratio).max(if safeguard > 0.1 { safeguard } else { 0.0 });
                forcing = forcing.min(params.max_forcing);
            }
            for (b, r) in self.rhs.iter_mut().zip(&self.r) {
                *b = -r;
            }
            // The max nodal measure is at most the 2-norm: a tenth of the tolerance in the
            // 2-norm is linear accuracy the tolerance cannot see.
            let floor = 0.1 * params.tolerance;
            let (converged, products) =
                self.linear_solve(system, forcing, floor, params, preconditioned_rhs);
            work.products += products;
            let products = if converged || fresh {
                products
            } else {
                // The kept factorisation has aged past use: a new one at this point.
                if system.refactorise().is_err() {
                    return finish(
                        Termination::FactorisationFailed,
                        iterations,
                        measure,
                        evaluations,
                        work,
                    );
                }
                evaluations.factorisations += 1;
                fresh = true;
                chord = chord_allowed;
                self.chord_contracts = true;
                // Not converged even so: the best iterate is still a descent direction to try.
                let (_, p) = self.linear_solve(system, forcing, floor, params, false);
                work.products += p;
                p
            };
            // Refinements of the linear model left to this iteration (`refine_step`).
            let mut refinements = MODEL_REFINEMENTS;
            if !fresh && products > params.stale_products {
                self.stale = true;
                if iterations == 1 && products > params.renew_first_products {
                    self.renew_first = RENEW_FIRST_CALLS;
                }
            }
            // Sufficient decrease of ‖R‖₂ or of the merit φ; φ'(0) = R·δ < 0 for an inexact
            // Newton direction where J's symmetric part is positive definite.
            let mut slope: f64 = self.r.iter().zip(&self.step).map(|(r, s)| r * s).sum();
            let mut alpha = 1.0;
            let mut halvings = 0;
            loop {
                for ((t, xi), s) in self.trial.iter_mut().zip(x.iter()).zip(&self.step) {
                    *t = xi + alpha * s;
                }
                let trial_potential = system.residual(&self.trial, &mut self.trial_r);
                evaluations.gradients += 1;
                let trial_norm = norm(&self.trial_r);
                let decreases =
                    trial_norm.is_finite() && trial_norm <= (1.0 - 1e-4 * alpha) * r_norm;
                // A full step refused: the model on the pieces the trial lands in, and the
                // step solved again before any backtracking.
                if alpha == 1.0 && !decreases && refinements > 0 {
                    refinements -= 1;
                    if let Some(p) = self.refine_step(system, x, forcing, floor, params) {
                        work.products += p;
                        slope = self.r.iter().zip(&self.step).map(|(r, s)| r * s).sum();
                        continue;
                    }
                }
                if decreases {
                    potential = trial_potential;
                    previous_norm = r_norm;
                    r_norm = trial_norm;
                    break;
                }
                let merit = if !trial_norm.is_finite() || !(slope < 0.0) {
                    f64::NAN
                } else if let (Some(p0), Some(p1)) = (potential, trial_potential) {
                    p1 - p0
                } else {
                    // Simpson on g(τ) = R(x + τδ)·δ over [0, α].
                    for ((m, xi), s) in self.mid.iter_mut().zip(x.iter()).zip(&self.step) {
                        *m = xi + 0.5 * alpha * s;
                    }
                    system.residual(&self.mid, &mut self.mid_r);
                    evaluations.gradients += 1;
                    let g =
                        |r: &[f64]| -> f64 { r.iter().zip(&self.step).map(|(r, s)| r * s).sum() };
                    alpha / 6.0 * (slope + 4.0 * g(&self.mid_r) + g(&self.trial_r))
                };
                if merit <= 1e-4 * alpha * slope {
                    potential = trial_potential;
                    previous_norm = r_norm;
                    r_norm = trial_norm;
                    break;
                }
                halvings += 1;
                if halvings > params.max_halvings {
                    if regularisation < 1.0 {
                        // Where slack twines leave the exact Jacobian (nearly) singular its
                        // step is not one the merit accepts: the iteration again from the
                        // same point with more of the regularisation.
                        regularisation = (regularisation * 100.0).clamp(1e-2, 1.0);
                        continue 'newton;
                    }
                    return finish(
                        Termination::LineSearchFailed,
                        iterations,
                        measure,
                        evaluations,
                        work,
                    );
                }
                // Minimiser of the quadratic through φ(0) = 0, φ'(0) and φ(α), kept in
                // [α/10, α/2]; halving where φ is not known.
                let next = if merit.is_finite() {
                    -slope * alpha * alpha / (2.0 * (merit - slope * alpha))
                } else {
                    0.5 * alpha
                };
                alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
            }
            // ‖R + αJδ‖ ≤ (1 − α)‖R‖ + α‖R + Jδ‖.
            predicted_norm = (1.0 - alpha) * previous_norm + alpha * self.linear_residual;
            regularisation = if alpha == 1.0 {
                regularisation * 0.01
            } else {
                (regularisation * 10.0).clamp(1e-3, 1.0)
            };
            if regularisation < 1e-8 {
                regularisation = 0.0;
            }
            measure = self.take_trial(system, x);
            progress(accepted(iterations, measure, alpha));
        }
    }

    /// Makes the trial point the iterate (`x`, and its residual `r`): its measure.
    fn take_trial<S: FactoredSystem>(&mut self, system: &S, x: &mut [f64]) -> f64 {
        x.copy_from_slice(&self.trial);
        std::mem::swap(&mut self.r, &mut self.trial_r);
        system.measure(&self.r)
    }
}

/// The progress report of an accepted step of length `step` at iteration `iteration`.
fn accepted(iteration: usize, residual: f64, step: f64) -> Progress {
    Progress {
        iteration,
        value: f64::NAN,
        residual,
        step,
    }
}

#[path = "corrector_linear.rs"]
mod linear;

#[cfg(test)]
#[path = "corrector_tests.rs"]
mod tests;
