//! Tests of `corrector.rs`.

use super::*;

/// `R_i(x) = x_i³ + 2 x_i − c_i + a (x_{i+1} − x_{i−1})`: symmetric when `a = 0` (the
/// gradient of Σ x⁴/4 + x² − c x), not otherwise; the preconditioner is the diagonal of
/// the Jacobian at the point of the last refactorisation (a lagged factorisation).
struct Cubic {
    c: Vec<f64>,
    a: f64,
    at: Vec<f64>,
    factor: Option<Vec<f64>>,
    refactorisations: usize,
}

impl FactoredSystem for Cubic {
    fn dim(&self) -> usize {
        self.c.len()
    }
    fn residual(&mut self, x: &[f64], r: &mut [f64]) -> Option<f64> {
        let n = x.len();
        for i in 0..n {
            let next = if i + 1 < n { x[i + 1] } else { 0.0 };
            let prev = if i > 0 { x[i - 1] } else { 0.0 };
            r[i] = x[i].powi(3) + 2.0 * x[i] - self.c[i] + self.a * (next - prev);
        }
        (self.a == 0.0).then(|| {
            x.iter()
                .zip(&self.c)
                .map(|(x, c)| x.powi(4) / 4.0 + x * x - c * x)
                .sum()
        })
    }
    fn measure(&self, r: &[f64]) -> f64 {
        r.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
    fn symmetric(&self) -> bool {
        self.a == 0.0
    }
    fn linearise(&mut self, x: &[f64], _regularisation: f64) {
        self.at = x.to_vec();
    }
    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]) {
        let n = v.len();
        for i in 0..n {
            let next = if i + 1 < n { v[i + 1] } else { 0.0 };
            let prev = if i > 0 { v[i - 1] } else { 0.0 };
            out[i] = (3.0 * self.at[i] * self.at[i] + 2.0) * v[i] + self.a * (next - prev);
        }
    }
    fn factorised(&self) -> bool {
        self.factor.is_some()
    }
    fn refactorise(&mut self) -> Result<(), String> {
        self.refactorisations += 1;
        self.factor = Some(self.at.iter().map(|x| 3.0 * x * x + 2.0).collect());
        Ok(())
    }
    fn precondition(&mut self, v: &mut [f64]) {
        for (x, d) in v.iter_mut().zip(self.factor.as_ref().expect("factorised")) {
            *x /= d;
        }
    }
}

fn cubic(n: usize, a: f64) -> Cubic {
    Cubic {
        c: (0..n).map(|i| 2.0 * (i as f64 * 0.3).sin()).collect(),
        a,
        at: vec![0.0; n],
        factor: None,
        refactorisations: 0,
    }
}

fn solves(a: f64) {
    let n = 30;
    let mut system = cubic(n, a);
    let mut x = vec![0.0; n];
    let params = CorrectorParams {
        tolerance: 1e-11,
        max_iterations: 30,
        ..Default::default()
    };
    let (report, work) = Corrector::new(n).solve(&mut system, &mut x, &params, |_| {});
    assert!(report.termination.converged(), "{report:?} {work:?}");
    let mut r = vec![0.0; n];
    system.residual(&x, &mut r);
    // The stopping rule, re-checked independently of the solver's own bookkeeping.
    assert!(system.measure(&r) <= 1e-11);
    // A kept factorisation is reused: fewer refactorisations than iterations.
    assert!(system.refactorisations < report.iterations, "{report:?}");
}

#[test]
fn converges_on_a_symmetric_system_with_a_kept_factorisation() {
    solves(0.0);
}

#[test]
fn converges_on_a_non_symmetric_system_with_a_kept_factorisation() {
    solves(0.4);
}

#[test]
fn a_warm_start_needs_no_refactorisation() {
    let n = 30;
    let mut system = cubic(n, 0.0);
    // Start next to the solution (of data 0.01 % off, by scalar Newton on x³ + 2x = c), so
    // the factorisation the first solve forms is one near its equilibrium, as a warm
    // step's is (a factorisation formed far away, at a cold start, is rightly renewed).
    let mut x = near_solution(&system, 0.9999);
    let params = CorrectorParams {
        tolerance: 1e-11,
        max_iterations: 30,
        ..Default::default()
    };
    let mut corrector = Corrector::new(n);
    let (first, work) = corrector.solve(&mut system, &mut x, &params, |_| {});
    assert!(
        first.termination.converged() && !work.stale,
        "{first:?} {work:?}"
    );
    let before = system.refactorisations;
    // A small change of the data: the kept factorisation still preconditions well (the
    // preconditioned Jacobian within ~1e-4 of the identity: each Krylov product gains
    // about four digits, so even the last solve, to 1e-12 absolute, stays within the
    // products that keep a factorisation).
    system.c.iter_mut().for_each(|c| *c *= 1.0001);
    let (report, work) = corrector.solve(&mut system, &mut x, &params, |_| {});
    assert!(report.termination.converged(), "{report:?}");
    assert_eq!(system.refactorisations, before, "{report:?} {work:?}");
}

/// After a call whose first solve found the kept factorisation aged, the next
/// `RENEW_FIRST_CALLS` calls renew it before their first solve even for a change the kept
/// one would precondition well; the call after them uses the kept one; `forget` clears it.
#[test]
fn an_aged_first_solve_renews_the_factorisation_at_the_start_of_the_next_calls() {
    let n = 30;
    let mut system = cubic(n, 0.0);
    let mut x = vec![0.0; n];
    let params = CorrectorParams {
        tolerance: 1e-11,
        max_iterations: 30,
        ..Default::default()
    };
    let mut corrector = Corrector::new(n);
    assert!(corrector
        .solve(&mut system, &mut x, &params, |_| {})
        .0
        .termination
        .converged());
    // The cold call's last solves may have marked its factorisation stale; forgotten, so the
    // next call's first solve uses the kept one.
    corrector.forget();
    // A start far from the last solve's point (as a predictor's after a large change): the
    // Jacobian's diagonal there is far from the kept one, so CG needs about as many products
    // as there are distinct ratios of the two (here ~n, more than 5).
    x.iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v += 1.5 * (i as f64 * 0.7).cos());
    let (report, work) = corrector.solve(&mut system, &mut x, &params, |_| {});
    assert!(report.termination.converged(), "{report:?}");
    assert_eq!(
        corrector.renew_first, RENEW_FIRST_CALLS,
        "{report:?} {work:?}"
    );
    let small = |system: &mut Cubic| system.c.iter_mut().for_each(|c| *c *= 1.0001);
    for call in 0..RENEW_FIRST_CALLS {
        small(&mut system);
        let before = system.refactorisations;
        let (report, _) = corrector.solve(&mut system, &mut x, &params, |_| {});
        assert!(report.termination.converged());
        assert_eq!(
            system.refactorisations,
            before + 1,
            "call {call}: renewed first"
        );
    }
    small(&mut system);
    let before = system.refactorisations;
    corrector.solve(&mut system, &mut x, &params, |_| {});
    assert_eq!(system.refactorisations, before, "the kept one tried again");
    corrector.renew_first = 2;
    corrector.forget();
    assert_eq!(corrector.renew_first, 0);
}

/// Start next to the solution of data `scale × c` (scalar Newton on x³ + 2x = c).
fn near_solution(system: &Cubic, scale: f64) -> Vec<f64> {
    system
        .c
        .iter()
        .map(|&c| {
            let mut x = 0.0;
            for _ in 0..30 {
                x -= (x * x * x + 2.0 * x - scale * c) / (3.0 * x * x + 2.0);
            }
            x
        })
        .collect()
}

/// Next to the point of the kept factorisation, the corrector converges by chord steps
/// alone: no Krylov product and no new factorisation; with chord steps off, the same call
/// takes Newton iterations and products. Both meet the stopping rule.
#[test]
fn near_the_kept_factorisation_chord_steps_alone_converge() {
    let n = 30;
    let run = |chord_contraction: f64| {
        let mut system = cubic(n, 0.0);
        let mut x = near_solution(&system, 0.9999);
        let params = CorrectorParams {
            tolerance: 1e-11,
            max_iterations: 30,
            chord_contraction,
            ..Default::default()
        };
        let mut corrector = Corrector::new(n);
        let (first, _) = corrector.solve(&mut system, &mut x, &params, |_| {});
        assert!(first.termination.converged(), "{first:?}");
        let before = system.refactorisations;
        system.c.iter_mut().for_each(|c| *c *= 1.0001);
        let (report, work) = corrector.solve(&mut system, &mut x, &params, |_| {});
        assert!(report.termination.converged(), "{report:?} {work:?}");
        let mut r = vec![0.0; n];
        system.residual(&x, &mut r);
        // The stopping rule, re-checked independently of the solver's own bookkeeping.
        assert!(system.measure(&r) <= 1e-11, "{report:?}");
        assert_eq!(system.refactorisations, before, "{report:?} {work:?}");
        work
    };
    let chord = run(CHORD_CONTRACTION);
    assert!(chord.chord_steps >= 1 && chord.products == 0, "{chord:?}");
    let newton = run(0.0);
    assert!(
        newton.chord_steps == 0 && newton.products >= 1,
        "{newton:?}"
    );
}

/// Far from the kept factorisation's point a chord step does not contract: the corrector
/// hands over to Newton within the same call, converges, and the next call does not try a
/// chord step first until the factorisation is renewed.
#[test]
fn a_chord_step_that_does_not_contract_hands_over_to_newton() {
    let n = 30;
    let mut system = cubic(n, 0.0);
    let mut x = near_solution(&system, 1.0);
    let params = CorrectorParams {
        tolerance: 1e-11,
        max_iterations: 30,
        ..Default::default()
    };
    let mut corrector = Corrector::new(n);
    corrector.solve(&mut system, &mut x, &params, |_| {});
    corrector.forget();
    // The data scaled by 3 moves the solution where x³'s slope differs from the kept
    // diagonal's by factors up to ~5: the chord's contraction is far above 0.3.
    system.c.iter_mut().for_each(|c| *c *= 3.0);
    let before = system.refactorisations;
    let (report, work) = corrector.solve(&mut system, &mut x, &params, |_| {});
    assert!(report.termination.converged(), "{report:?} {work:?}");
    assert!(work.chord_steps >= 1 && work.products >= 1, "{work:?}");
    // Skipped from now on unless a new factorisation was formed after the failed one.
    if system.refactorisations == before {
        assert!(!corrector.chord_contracts);
    }
}
