//! The solvers on the model: Newton and the paper's PR-CG reach the same equilibrium of a small
//! cod-end (to the bound the residual allows), pure Newton converges quadratically at the end
//! and the default (lagged-factorisation) Newton keeps its chord contract, the reports are
//! consistent (iterations, residuals, evaluation counts) and the iteration cap is
//! respected — through the generic solvers directly and through `Scene`.
//!
//! The bound used to compare two approximate equilibria: near the minimiser the energy is
//! strongly convex with modulus μ = λ_min(Hessian) (every twine taut), so a point x with
//! gradient g is within |g|₂/μ of the minimiser, and two points are within the sum.

mod common;

use codend::model::{SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, Opening};
use codend::scene::{Method, Scene, SceneError};
use codend::solver::{
    CholeskyError, ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective,
    Report, Termination,
};
use common::{
    dense_hessian, gradient, norm, positions_of, small_codend_energy, small_scene_config,
    smallest_eigenvalue, stretches, EnergyProblem,
};
use nalgebra::Vector3;
use std::time::{Duration, Instant};

/// An elliptic opening for the small net (semi-axes 0.14 × 0.09 m, within its reach of
/// 0.255 m): not axisymmetric, so the scene's initial guess is not the answer.
fn ellipse() -> Opening {
    Opening::Ellipse { a: 0.14, b: 0.09 }
}

fn circle() -> Opening {
    Opening::Ellipse { a: 0.12, b: 0.12 }
}

/// Newton's tolerance for a reference solution, N: ~30× the rounding floor of the small net's
/// forces (Newton reaches ~3e-12 N there: tensions ~0.5 N, stiffness ~6e4 N/m).
const NEWTON_TOL: f64 = 1e-10;

/// CG's tolerance, N: the default stopping rule; PR-CG reaches it on this net from the
/// paper's cone in ~34,000 iterations (~2 s).
const CG_TOL: f64 = 1e-6;

const SLACK_EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

/// Pure Newton: a fresh factorisation every iteration (no chord steps).
fn pure_newton(tolerance: f64, max_iterations: usize) -> NewtonParams {
    NewtonParams {
        tolerance,
        max_iterations,
        reuse_factorisation: false,
        ..Default::default()
    }
}

fn newton_params(tolerance: f64, max_iterations: usize) -> NewtonParams {
    NewtonParams {
        tolerance,
        max_iterations,
        ..Default::default()
    }
}

/// Runs Newton with `params` from `z`; returns the report and the per-iteration residuals.
fn newton(energy: &TotalEnergy, z: &mut [f64], params: &NewtonParams) -> (Report, Vec<f64>) {
    let mut problem = EnergyProblem(energy);
    let mut solver = Newton::new(&problem).expect("symbolic analysis");
    let mut residuals = Vec::new();
    let report = solver.minimise(&mut problem, z, params, |p| residuals.push(p.residual));
    (report, residuals)
}

fn cg(energy: &TotalEnergy, z: &mut [f64], tolerance: f64, cap: usize) -> (Report, usize) {
    let mut problem = EnergyProblem(energy);
    let mut solver = ConjugateGradient::new(problem.dim());
    let params = ConjugateGradientParams {
        tolerance,
        max_iterations: cap,
        ..Default::default()
    };
    let mut calls = 0;
    let report = solver.minimise(&mut problem, z, &params, |_| calls += 1);
    (report, calls)
}

/// What every report must say about itself: its residual and value are those of the returned
/// point, Converged iff residual ≤ tolerance, and the evaluations cover the iterations.
fn check_report(energy: &TotalEnergy, z: &[f64], report: &Report, tolerance: f64) {
    let g = gradient(energy, z);
    let residual = TotalEnergy::max_nodal_force(&g);
    // Same point, same arithmetic: equal up to the last bit or two.
    assert!(
        (report.residual - residual).abs() <= 1e-12 * residual,
        "report residual {} but the returned point has {residual}",
        report.residual
    );
    let value = energy.value(z);
    assert!(
        (report.value - value).abs() <= 1e-12 * (1.0 + value.abs()),
        "report value {} but the returned point has {value}",
        report.value
    );
    match report.termination {
        Termination::Converged => assert!(report.residual <= tolerance, "{report:?}"),
        _ => assert!(report.residual > tolerance, "stopped early: {report:?}"),
    }
    // The starting point and each iteration's accepted point were evaluated.
    assert!(
        report.evaluations.gradients > report.iterations,
        "{report:?}"
    );
    assert!(report.evaluations.values > report.iterations, "{report:?}");
}

/// Smallest Hessian eigenvalue at `z` without the slack regularisation, after checking that no
/// twine is slack there (the bound needs stiffness in every direction).
fn strong_convexity(codend: &Codend, energy: &TotalEnergy, z: &[f64]) -> f64 {
    let x = positions_of(energy, z);
    let slack = stretches(&codend.net, &x)
        .iter()
        .filter(|&&t| t <= 1.0)
        .count();
    assert_eq!(slack, 0, "the comparison bound needs every twine taut");
    let mut exact = TotalEnergy::new(&codend.net, TwineLaw::paper(), SLACK_EXACT);
    exact.set_reference(&x);
    let mu = smallest_eigenvalue(&dense_hessian(&exact, &vec![0.0; z.len()]));
    assert!(mu > 0.0, "not a strict minimum: λ_min = {mu}");
    mu
}

fn distance(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm_squared())
        .sum::<f64>()
        .sqrt()
}

#[test]
fn newton_and_cg_reach_the_same_equilibrium_of_a_small_codend() {
    // Both from the paper's cone, on the energy directly.
    let (codend, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let n = energy.dim();
    let mut zn = vec![0.0; n];
    let (rn, _) = newton(&energy, &mut zn, &pure_newton(NEWTON_TOL, 200));
    assert_eq!(rn.termination, Termination::Converged, "{rn:?}");
    let mut zl = vec![0.0; n];
    let (rl, _) = newton(&energy, &mut zl, &newton_params(NEWTON_TOL, 200));
    assert_eq!(rl.termination, Termination::Converged, "{rl:?}");
    let mut zc = vec![0.0; n];
    let (rc, _) = cg(&energy, &mut zc, CG_TOL, 200_000);
    assert_eq!(rc.termination, Termination::Converged, "{rc:?}");

    // μ at Newton's point; the points differ by < 1e-4 m, over which the Hessian (twine
    // stiffness ~6e4 N/m, tension ~0.5 N) changes by far less than half, so μ/2 holds on
    // the whole segment: hence the factor 2.
    let mu = strong_convexity(&codend, &energy, &zn);
    let xn = positions_of(&energy, &zn);
    for (z, what) in [(&zl, "lagged Newton"), (&zc, "PR-CG")] {
        let bound = 2.0 * (norm(&gradient(&energy, &zn)) + norm(&gradient(&energy, z))) / mu;
        let diff = distance(&xn, &positions_of(&energy, z));
        assert!(
            diff <= bound,
            "{what}: |x − x_newton| = {diff:e} m > bound {bound:e} m (μ = {mu} N/m)"
        );
    }
}

/// A stronger flow than the scenes start with: the update warm-starts from the previous
/// equilibrium, which is then not the answer (the circle's initial guess already is).
const FASTER: Vector3<f64> = Vector3::new(1.3, 0.0, 0.0);

/// Newton and CG scenes on the same small cod-end at the default 1e-6 N, built and then moved
/// to a stronger flow: same equilibrium.
fn scene_solvers_agree(opening: Opening, tolerance: f64) {
    let mut scenes = Vec::new();
    for method in [Method::Newton, Method::Cg] {
        let mut config = small_scene_config(opening);
        config.solver.method = method;
        config.solver.tolerance = tolerance;
        config.solver.max_iterations = 100_000;
        let mut scene = Scene::new(&config, None)
            .unwrap_or_else(|e| panic!("{method:?} scene on {opening:?}: {e}"));
        let inputs = codend::scene::Inputs {
            flow: FASTER,
            ..scene.inputs()
        };
        let report = scene
            .update(inputs)
            .unwrap_or_else(|e| panic!("{method:?} update on {opening:?}: {e}"));
        assert!(
            report.iterations > 0,
            "{method:?}: nothing to solve: {report:?}"
        );
        assert!(
            report.converged && report.residual <= tolerance,
            "{method:?}: {report:?}"
        );
        scenes.push(scene);
    }
    let (sn, sc) = (&scenes[0], &scenes[1]);
    let codend = sn.codend().expect("a generated cod-end");
    let mut energy = common::codend_energy(
        codend,
        &codend::model::LoadModel::paper(),
        FASTER,
        SlackStiffness::default(),
    );
    energy.set_reference(sn.positions());
    let zero = vec![0.0; energy.dim()];
    let mu = strong_convexity(codend, &energy, &zero);
    // Each scene's residual is ≤ 1e-6 N per free node: |g|₂ ≤ √n_free · residual. The factor
    // 2 is the margin on μ along the segment, as above.
    let nf = (energy.dim() / 3) as f64;
    let bound = 2.0 * nf.sqrt() * (sn.outputs().residual + sc.outputs().residual) / mu;
    let diff = distance(sn.positions(), sc.positions());
    assert!(
        diff <= bound,
        "|x_cg − x_newton| = {diff:e} m > bound {bound:e} m"
    );
    let dc = (sn.outputs().codend - sc.outputs().codend).norm();
    assert!(
        dc <= bound,
        "cod-end positions differ by {dc:e} m > {bound:e} m"
    );
}

#[test]
fn newton_and_cg_scenes_agree_on_a_small_circle() {
    scene_solvers_agree(circle(), CG_TOL);
}

#[test]
fn newton_and_cg_scenes_agree_on_a_small_ellipse() {
    // PR-CG crawls below ~3e-6 N on this ellipse (>1e5 iterations: the net's stiffness ratio);
    // the agreement bound is built from the residuals reached, so a 1e-5 N stop is as strict.
    scene_solvers_agree(ellipse(), 1e-5);
}

#[test]
fn cg_line_search_does_not_give_up_above_the_rounding_floor() {
    // The energy is convex: a descent method with a line search can always make progress
    // until rounding stops it. Newton shows the floor of this net's forces is ~3e-12 N; a
    // tolerance of 1e-8 N is far above it. PR-CG may be slow (the cap), but it must not
    // report that no step along its direction decreases the energy or the residual.
    let (_, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let mut z = vec![0.0; energy.dim()];
    let (report, _) = cg(&energy, &mut z, 1e-8, 40_000);
    check_report(&energy, &z, &report, 1e-8);
    assert_ne!(
        report.termination,
        Termination::LineSearchFailed,
        "PR-CG line search gave up at residual {:e} N after {} iterations",
        report.residual,
        report.iterations
    );
}

/// Tail of a convergence history: the pairs (r_k, r_{k+1}) with r_k ≤ 0.1 N (Newton's local
/// regime on these nets: r < 1/C with the constants C ≲ 100 /N seen below) and r_{k+1} at
/// least three times the last residual (which sits at the rounding floor, ~3e-12 N here:
/// below that the residual is noise).
fn tail(residuals: &[f64]) -> Vec<(f64, f64)> {
    let floor = 3.0 * residuals.iter().cloned().fold(f64::INFINITY, f64::min);
    residuals
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(a, b)| a <= 0.1 && b >= floor)
        .collect()
}

/// Quadratic convergence in the tail: (1) r_{k+1} ≤ C r_k² with one modest constant, C ≤ 1e3
/// /N (a few /N to ~100 /N on these nets); (2) the contraction ratio ρ_k = r_{k+1}/r_k
/// shrinks from step to step (ρ_k ≈ C r_k for quadratic convergence, while linear convergence
/// keeps ρ constant and then C = ρ/r_k grows as 1/r_k).
fn assert_quadratic_tail(residuals: &[f64], what: &str) {
    let pairs = tail(residuals);
    assert!(
        pairs.len() >= 2,
        "{what}: tail too short to judge: {residuals:?}"
    );
    for &(a, b) in &pairs {
        let c = b / (a * a);
        assert!(
            c <= 1e3,
            "{what}: r = {a:e} → {b:e} N gives r_(k+1)/r_k² = {c:e} /N: not quadratic \
             (tail {pairs:?})"
        );
    }
    for w in pairs.windows(2) {
        let (rho0, rho1) = (w[0].1 / w[0].0, w[1].1 / w[1].0);
        assert!(
            rho1 < rho0,
            "{what}: contraction ratio grew from {rho0:e} to {rho1:e}: not superlinear \
             (tail {pairs:?})"
        );
    }
}

#[test]
fn newton_converges_quadratically_at_the_end() {
    // At 3 m/s (9× the loads of 1 m/s) every twine is taut by at least 6.7e-5 at the
    // equilibrium (measured), so the iterates of Newton's local regime do not cross the law's
    // kink at t = 1 (where the Hessian jumps by k1/l0). At 1 m/s the least stretched twines of
    // these small nets are within 8e-6 of it, and whether the last steps cross it was a
    // matter of rounding: a change of factorisation (faer's simplicial to its supernodal one)
    // made the circle's tail one linear step longer.
    for opening in [ellipse(), circle()] {
        let codend = Codend::new(common::small_spec(), opening).unwrap();
        let energy = common::codend_energy(
            &codend,
            &codend::model::LoadModel::paper(),
            Vector3::new(3.0, 0.0, 0.0),
            SlackStiffness::default(),
        );
        let mut z = vec![0.0; energy.dim()];
        let (report, residuals) = newton(&energy, &mut z, &pure_newton(1e-11, 200));
        assert_eq!(report.termination, Termination::Converged, "{report:?}");
        assert_quadratic_tail(&residuals, &format!("pure Newton on {opening:?}"));
    }
}

#[test]
fn default_newton_tail_keeps_the_documented_chord_contraction() {
    // The default parameters keep an old factorisation while a step cuts the residual by
    // `lagged_contraction` (chord steps: linear, not quadratic, at the end — by design) and
    // refactorise after a step that does not. Observable contract: in the tail no two steps in
    // a row contract by less than that factor, and the tolerance is reached.
    for opening in [ellipse(), circle()] {
        let (_, energy) = small_codend_energy(opening, SlackStiffness::default());
        let mut z = vec![0.0; energy.dim()];
        let params = newton_params(1e-11, 200);
        let (report, residuals) = newton(&energy, &mut z, &params);
        assert_eq!(report.termination, Termination::Converged, "{report:?}");
        // Only below 1e-2 N: a fresh Newton step contracts by ρ ≈ C·r (C ≈ 6 /N measured at
        // r ≈ 0.05 N on this net), so above that even a refactorised step may be "slow".
        let pairs: Vec<_> = tail(&residuals)
            .into_iter()
            .filter(|&(a, _)| a <= 1e-2)
            .collect();
        assert!(pairs.len() >= 2, "tail too short: {residuals:?}");
        for w in pairs.windows(2) {
            let (rho0, rho1) = (w[0].1 / w[0].0, w[1].1 / w[1].0);
            assert!(
                rho0 <= params.lagged_contraction || rho1 <= params.lagged_contraction,
                "{opening:?}: two slow steps in a row ({rho0:e}, {rho1:e}); tail {pairs:?}"
            );
        }
    }
}

#[test]
fn reports_are_consistent() {
    let (_, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let n = energy.dim();
    for (params, what) in [
        (pure_newton(NEWTON_TOL, 200), "pure Newton"),
        (newton_params(NEWTON_TOL, 200), "default Newton"),
    ] {
        let mut z = vec![0.0; n];
        let mut problem = EnergyProblem(&energy);
        let mut solver = Newton::new(&problem).expect("symbolic analysis");
        let mut calls = Vec::new();
        let report = solver.minimise(&mut problem, &mut z, &params, |p| calls.push(p));
        assert_eq!(
            report.termination,
            Termination::Converged,
            "{what}: {report:?}"
        );
        check_report(&energy, &z, &report, NEWTON_TOL);
        let e = report.evaluations;
        assert_eq!(
            calls.len(),
            report.iterations,
            "{what}: one progress call per iteration"
        );
        for (k, p) in calls.iter().enumerate() {
            assert_eq!(p.iteration, k + 1, "{what}: progress numbering");
        }
        assert_eq!(calls.last().unwrap().residual, report.residual, "{what}");
        // The workspace's gradient is the returned point's.
        assert_eq!(solver.gradient(), &gradient(&energy, &z)[..], "{what}");
        if params.reuse_factorisation {
            // Chord steps reuse a factorisation: at most one Hessian per iteration, and a
            // fresh workspace must factorise at least once.
            assert!(
                e.hessians >= 1 && e.hessians <= report.iterations,
                "{what}: {e:?}"
            );
        } else {
            assert_eq!(
                e.hessians, report.iterations,
                "{what}: one Hessian per iteration"
            );
            assert!(e.factorisations >= report.iterations, "{what}: {e:?}");
        }
        // Each Hessian is factorised at least once (more with diagonal shifts).
        assert!(e.factorisations >= e.hessians, "{what}: {e:?}");

        // Started at its own solution: converged at once, no work beyond one evaluation.
        let again = solver.minimise(&mut problem, &mut z, &params, |_| {});
        assert_eq!(again.termination, Termination::Converged);
        assert_eq!(again.iterations, 0);
        assert_eq!(again.evaluations.gradients, 1);
        assert_eq!(again.evaluations.factorisations, 0);
    }

    let mut z = vec![0.0; n];
    let (report, calls) = cg(&energy, &mut z, CG_TOL, 200_000);
    assert_eq!(report.termination, Termination::Converged, "{report:?}");
    check_report(&energy, &z, &report, CG_TOL);
    assert_eq!(
        calls, report.iterations,
        "CG: one progress call per iteration"
    );
    assert_eq!(report.evaluations.hessians, 0);
    assert_eq!(report.evaluations.factorisations, 0);
}

#[test]
fn iteration_caps_are_respected() {
    let (_, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let n = energy.dim();
    for cap in [0, 1, 3] {
        for params in [pure_newton(1e-12, cap), newton_params(1e-12, cap)] {
            let mut z = vec![0.0; n];
            let (report, _) = newton(&energy, &mut z, &params);
            assert_eq!(report.termination, Termination::MaxIterations, "{report:?}");
            assert_eq!(report.iterations, cap, "{report:?}");
            assert!(report.evaluations.hessians <= cap, "{report:?}");
            check_report(&energy, &z, &report, 1e-12);
        }
        let mut z = vec![0.0; n];
        let (report, calls) = cg(&energy, &mut z, 1e-12, cap * 17);
        assert_eq!(report.termination, Termination::MaxIterations, "{report:?}");
        assert_eq!(report.iterations, cap * 17);
        assert_eq!(calls, cap * 17);
        check_report(&energy, &z, &report, 1e-12);
    }
}

#[test]
fn a_passed_deadline_stops_every_solver_before_its_first_iteration() {
    // A deadline already passed when the solve starts: whatever the machine's speed, no
    // iteration may begin, and the point is the start.
    let (_, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let n = energy.dim();
    let deadline = Some(Instant::now());
    let mut z = vec![0.0; n];
    let params = NewtonParams {
        deadline,
        ..newton_params(1e-12, 200)
    };
    let (report, residuals) = newton(&energy, &mut z, &params);
    assert_eq!(report.termination, Termination::TimeLimit, "{report:?}");
    assert_eq!((report.iterations, residuals.len()), (0, 0), "{report:?}");
    assert!(z.iter().all(|&v| v == 0.0));
    check_report(&energy, &z, &report, 1e-12);
    let mut problem = EnergyProblem(&energy);
    let params = ConjugateGradientParams {
        tolerance: 1e-12,
        deadline,
        ..Default::default()
    };
    let report = ConjugateGradient::new(n).minimise(&mut problem, &mut z, &params, |_| {});
    assert_eq!(report.termination, Termination::TimeLimit, "{report:?}");
    assert_eq!(report.iterations, 0, "{report:?}");
    // A deadline far ahead changes nothing: the same iterations to the same bits.
    let far = NewtonParams {
        deadline: Some(Instant::now() + Duration::from_secs(3600)),
        ..newton_params(1e-10, 200)
    };
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let (with, _) = newton(&energy, &mut a, &far);
    let (without, _) = newton(&energy, &mut b, &newton_params(1e-10, 200));
    assert_eq!(with, without);
    assert_eq!(a, b);
}

#[test]
fn newton_refuses_a_workspace_above_its_allowance_before_allocating_it() {
    let (_, energy) = small_codend_energy(ellipse(), SlackStiffness::default());
    let problem = EnergyProblem(&energy);
    let built = Newton::new(&problem).expect("symbolic analysis");
    let bytes = built.bytes();
    // The workspace holds at least its Hessian values and its factor's (no fewer entries than
    // the matrix): two words per stored entry.
    let entries = energy.pattern().row_idx.len();
    assert!(
        bytes >= 2 * 8 * entries,
        "{bytes} bytes for {entries} entries"
    );
    // Exactly what it takes is allowed; a byte less is refused with the figures.
    assert!(Newton::within(&problem, bytes).is_ok());
    match Newton::within(&problem, bytes - 1) {
        Err(CholeskyError::TooLarge {
            needed_bytes,
            allowed_bytes,
        }) => assert_eq!((needed_bytes, allowed_bytes), (bytes, bytes - 1)),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!(
            "a workspace of {bytes} bytes was built within {}",
            bytes - 1
        ),
    }
}

#[test]
fn scene_reports_are_consistent_and_the_cap_is_respected() {
    // The circle's initial guess is its equilibrium (a solve of no iterations); the ellipse's
    // is not.
    for (method, opening) in [
        (Method::Newton, circle()),
        (Method::Newton, ellipse()),
        (Method::Cg, circle()),
    ] {
        let mut config = small_scene_config(opening);
        config.solver.method = method;
        config.solver.max_iterations = 100_000;
        let mut scene = Scene::new(&config, None).expect("small scene solves");
        let r = scene.last_report();
        assert!(
            r.converged && r.termination == Termination::Converged,
            "{r:?}"
        );
        assert!(r.residual <= config.solver.tolerance, "{r:?}");
        assert!(r.substeps >= 1 && r.gradients > r.iterations, "{r:?}");
        match method {
            // A fresh scene has no factorisation to reuse: any Newton iteration needs one.
            Method::Newton => assert!(r.iterations == 0 || r.factorisations >= 1, "{r:?}"),
            Method::Cg => assert_eq!(r.factorisations, 0, "{r:?}"),
        }
        // The outputs' residual is recomputed from absolute positions: it may differ from the
        // solver's by rounding of ~1 m coordinates times the stiffness (~1e-11 N).
        let out = scene.outputs().residual;
        assert!(
            out <= config.solver.tolerance + 1e-9,
            "outputs residual {out:e}"
        );
        // The same inputs again: nothing to do.
        let inputs = scene.inputs();
        let again = scene.update(inputs).expect("no-op update");
        assert_eq!((again.iterations, again.substeps), (0, 0), "{again:?}");
        assert!(again.converged);
    }

    // A cap too small for the tolerance: the cold solve fails with a report that says so.
    let cap = 2;
    let mut config = small_scene_config(ellipse());
    config.solver.max_iterations = cap;
    config.solver.tolerance = 1e-12;
    match Scene::new(&config, None) {
        Err(SceneError::NotConverged(r)) => {
            assert!(!r.converged, "{r:?}");
            assert_eq!(r.termination, Termination::MaxIterations, "{r:?}");
            assert!(r.substeps >= 1, "{r:?}");
            assert!(
                r.iterations <= cap * r.substeps,
                "cap {cap} per sub-step broken: {r:?}"
            );
            assert!(r.residual > 1e-12, "{r:?}");
        }
        Err(e) => panic!("expected NotConverged, got {e}"),
        Ok(s) => panic!("converged in {:?} with a cap of {cap}", s.last_report()),
    }
}
