//! The runs the sections time: the methods and starts compared, a minimisation to the smallest
//! tolerance, cold runs (what `Scene::new` does) and warm runs (what `Scene::update` does, with
//! its warm-start guess and the Newton workspace a solved scene holds), medians over repeats,
//! and the reference equilibrium every error is measured against.

use crate::common::median;
use crate::problem::{codend_spec, Answer, Problem};
use crate::tracker::{Point, Run, Tracked, Tracker};
use crate::{LEVELS, REFERENCE_TOLERANCE, TOLERANCES};
use codend::model::TotalEnergy;
use codend::net::{Codend, CONE_STRETCH};
use codend::scene::{EnergyObjective, Scene, SceneConfig, SolverSettings};
use codend::solver::{
    ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective, PaperStoppingRule,
    Report, Termination,
};
use nalgebra::Vector3;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// codend's default: damped Newton, line minimisation, lagged factorisation.
    Newton,
    /// The same with `reuse_factorisation: false`: one factorisation per iteration.
    NewtonNoLag,
    /// The paper's Polak–Ribière+ CG with line minimisation, capped.
    Cg,
    /// The paper's method: the same CG, also stopped by the paper's energy rule.
    PaperCg,
}

impl Method {
    pub fn is_newton(self) -> bool {
        matches!(self, Method::Newton | Method::NewtonNoLag)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// codend's initial guess: the mapped axisymmetric sector equilibrium.
    Guess,
    /// The paper's cone.
    Cone,
}

fn newton_params(method: Method, tolerance: f64) -> NewtonParams {
    NewtonParams {
        tolerance,
        max_iterations: SolverSettings::default_max_iterations(codend::scene::Method::Newton),
        reuse_factorisation: method == Method::Newton,
        ..Default::default()
    }
}

/// Minimises to the smallest tolerance, from displacement 0 (the energy's reference).
/// `cap` caps the CG iterations (Newton keeps its default cap).
fn minimise(tracker: &Tracker, method: Method, newton: Option<&mut Newton>, cap: usize) -> Run {
    let mut objective = Tracked(tracker);
    let mut z = vec![0.0; objective.dim()];
    let tolerance = TOLERANCES[LEVELS - 1];
    let report = match method {
        Method::Newton | Method::NewtonNoLag => {
            let newton = newton.expect("a Newton workspace");
            let params = newton_params(method, tolerance);
            newton.minimise(&mut objective, &mut z, &params, |p| tracker.progress(p))
        }
        Method::Cg | Method::PaperCg => {
            let params = ConjugateGradientParams {
                tolerance,
                max_iterations: cap,
                paper_rule: (method == Method::PaperCg).then(PaperStoppingRule::default),
                ..Default::default()
            };
            ConjugateGradient::new(z.len())
                .minimise(&mut objective, &mut z, &params, |p| tracker.progress(p))
        }
    };
    let now = Instant::now();
    let s = tracker.state.borrow();
    let end = Point {
        seconds: tracker.seconds(now, &s),
        iteration: report.iterations,
        answer: tracker.answer(&z, report.residual),
    };
    Run {
        reached: s.reached,
        start: s.start.expect("the solver evaluates its start"),
        end,
        termination: report.termination,
    }
}

/// A cold run: the time includes building the net and the start (for the guess:
/// `Scene::unsolved`, i.e. net, lift directions, sector solve and mapping), the symbolic
/// analysis and the solve — what `Scene::new` does.
pub fn cold_run(
    config: &SceneConfig,
    problem: &Problem,
    method: Method,
    start: Start,
    cg_cap: usize,
) -> Run {
    let t0 = Instant::now();
    let (positions, untimed, energy) = match start {
        Start::Guess => {
            let scene = Scene::unsolved(config, None).expect("scene builds");
            // The scene built this energy already; ours is a duplicate, not timed.
            let t = Instant::now();
            let energy = problem.energy();
            (
                scene.positions().to_vec(),
                t.elapsed().as_secs_f64(),
                energy,
            )
        }
        Start::Cone => {
            let codend = Codend::new(codend_spec(config), config.opening).expect("cod-end");
            (codend.cone(CONE_STRETCH), 0.0, problem.energy())
        }
    };
    let mut energy = energy;
    energy.set_reference(&positions);
    energy.set_loads(&problem.loads);
    let tracker = Tracker::new(problem, &energy, t0, untimed);
    let mut newton = method
        .is_newton()
        .then(|| Newton::new(&EnergyObjective(&energy)).expect("Hessian pattern"));
    minimise(&tracker, method, newton.as_mut(), cg_cap)
}

/// A warm run: the time includes the warm-start guess, the loads at the new inputs and the
/// solve — what `Scene::update` does. `newton` is the workspace as the scene holds it.
pub fn warm_run(
    base: &[Vector3<f64>],
    base_size: (f64, f64),
    target: &Problem,
    energy: &mut TotalEnergy,
    method: Method,
    newton: Option<&mut Newton>,
    cg_cap: usize,
) -> Run {
    let t0 = Instant::now();
    // The library's own warm-start guess (what `Scene::update` starts from).
    let mut guess = Vec::new();
    codend::scene::warm_start_guess(&target.net, base, base_size, target.size, &mut guess);
    let mut loads = vec![Vector3::zeros(); guess.len()];
    target
        .load_model
        .nodal_loads(&target.net, &target.radial, target.flow, &mut loads);
    energy.set_reference(&guess);
    energy.set_loads(&loads);
    let tracker = Tracker::new(target, energy, t0, 0.0);
    minimise(&tracker, method, newton, cg_cap)
}

/// A Newton workspace as a scene holds it after its first solve (symbolic analysis done, the
/// last factorisation kept), and the equilibrium that solve reached.
pub fn solved_workspace(
    problem: &Problem,
    guess: &[Vector3<f64>],
    energy: &mut TotalEnergy,
    tolerance: f64,
) -> (Newton, Vec<Vector3<f64>>, Report) {
    energy.set_reference(guess);
    energy.set_loads(&problem.loads);
    let mut objective = EnergyObjective(energy);
    let mut newton = Newton::new(&objective).expect("Hessian pattern");
    let mut z = vec![0.0; objective.dim()];
    let params = newton_params(Method::Newton, tolerance);
    let report = newton.minimise(&mut objective, &mut z, &params, |_| {});
    let mut positions = Vec::new();
    energy.positions(&z, &mut positions);
    (newton, positions, report)
}

/// Median over repeats of the times; the iterates are the same in every repeat.
pub fn median_run(runs: Vec<Run>) -> Run {
    let mut out = runs[0].clone();
    for k in 0..LEVELS {
        let times: Option<Vec<f64>> = runs
            .iter()
            .map(|r| r.reached[k].map(|p| p.seconds))
            .collect();
        out.reached[k] = match (times, out.reached[k]) {
            (Some(t), Some(mut p)) => {
                p.seconds = median(t);
                Some(p)
            }
            _ => None,
        };
    }
    out.end.seconds = median(runs.iter().map(|r| r.end.seconds).collect());
    out.start.seconds = median(runs.iter().map(|r| r.start.seconds).collect());
    for r in &runs[1..] {
        if r.end.iteration != out.end.iteration {
            eprintln!(
                "warning: repeats differ in iterations ({} vs {}): the run is not deterministic",
                r.end.iteration, out.end.iteration
            );
        }
    }
    out
}

pub struct Reference {
    pub answer: Answer,
    pub termination: Termination,
    pub iterations: usize,
}

/// Newton from `guess` to [`REFERENCE_TOLERANCE`] (or as far as rounding lets it go).
pub fn solve_reference(problem: &Problem, guess: &[Vector3<f64>]) -> Reference {
    let mut energy = problem.energy();
    energy.set_reference(guess);
    energy.set_loads(&problem.loads);
    let mut objective = EnergyObjective(&energy);
    let mut newton = Newton::new(&objective).expect("Hessian pattern");
    let mut z = vec![0.0; objective.dim()];
    let params = newton_params(Method::Newton, REFERENCE_TOLERANCE);
    let report = newton.minimise(&mut objective, &mut z, &params, |_| {});
    let mut positions = Vec::new();
    energy.positions(&z, &mut positions);
    Reference {
        answer: problem.answer(&positions, report.residual),
        termination: report.termination,
        iterations: report.iterations,
    }
}

pub fn guess_of(config: &SceneConfig) -> Vec<Vector3<f64>> {
    Scene::unsolved(config, None)
        .expect("scene builds")
        .positions()
        .to_vec()
}
