//! Run time against error (issue 4): what does an answer of a given accuracy cost?
//!
//! For each scene (paper-circle, paper-ellipse) the reference is Newton's equilibrium at a
//! residual of 1e-11 N (or the smallest it reaches). Every method is run once to 1e-10 N
//! with a per-iteration callback; when its residual first reaches each tolerance 1e-1 … 1e-10 N
//! the iterate is taken and compared with the reference: cod-end position (m), force on the
//! opening (N), max stretch, and the residual itself. The iterates of a method do not depend
//! on its tolerance (only where it stops does), so this one run is exactly the set of runs to
//! each tolerance, minus their repeated beginnings. The time of the bookkeeping (copying the
//! accepted iterate, computing its outputs) is measured and subtracted.
//!
//! Starts: cold (building the net and the initial guess included in the time) and warm (from
//! the base equilibrium after a 5 % flow change or a 2 % opening change, guessed the way
//! `Scene::update` does it, with the Newton workspace — and so its lagged factorisation — as
//! a scene holds it after its first solve). Also: the resolution study (the same physical net
//! at 25×13 … 200×104 meshes), the scaling of the cold solve with node count, the paper's own
//! stopping rule, and the FMU-level timings (`fmi2ExitInitializationMode`, `fmi2DoStep`) with
//! peak memory.
//!
//! `cargo bench --bench work_precision`; `CODEND_BENCH_QUICK=1` for the development run (circle
//! only, small caps). Knobs: `CODEND_BENCH_REPEATS`, `CODEND_BENCH_CG_ITERATIONS`,
//! `CODEND_BENCH_PAPER_CG_ITERATIONS`, `CODEND_BENCH_SCENES` (comma-separated names). Writes
//! `target/bench/work-precision.md` and the PNGs in `docs/bench/`.

mod common;

use codend::fmi::types::*;
use codend::fmi::variables::by_name;
use codend::fmi::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeInstance,
    fmi2GetInteger, fmi2Instantiate, fmi2SetReal, fmi2SetupExperiment, GUID,
};
use codend::model::{
    AxisymmetricCodend, LoadModel, NetForces, SlackStiffness, TotalEnergy, TwineLaw,
};
use codend::net::{Codend, CodendSpec, Net, CONE_STRETCH};
use codend::scene::{
    EnergyObjective, Inputs, NetSource, Scene, SceneConfig, SolveReport, SolverSettings,
};
use codend::solver::{
    ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective, PaperStoppingRule,
    Progress, Report, SparseCholesky, SparseHessian, Termination,
};
use common::plot::{self, Marker, Panel, Series, PALETTE};
use common::{duration, env_usize, median, proc_status_kb};
use nalgebra::Vector3;
use std::cell::RefCell;
use std::ffi::CString;
use std::fmt::Write as _;
use std::time::Instant;

/// Tolerances on the largest nodal residual force, N.
const TOLERANCES: [f64; 10] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
const LEVELS: usize = TOLERANCES.len();
/// Index of 1e-6 N, the default tolerance, in [`TOLERANCES`].
const DEFAULT_LEVEL: usize = 5;
/// Residual of the reference equilibrium, N.
const REFERENCE_TOLERANCE: f64 = 1e-11;
/// Warm starts: flow speed × 1.05, opening semi-axes × 1.02.
const FLOW_CHANGE: f64 = 1.05;
const OPENING_CHANGE: f64 = 1.02;
/// The paper net (meshes around, along; mesh side, m), which the resolution study scales.
const PAPER_MESHES_AROUND: usize = 100;
const PAPER_MESHES_ALONG: usize = 52;
const PAPER_MESH_SIDE: f64 = 0.05;
/// The paper's max stretch and CG iteration count (its Section 5), for the stopping-rule table.
const PAPER_CG: [(&str, f64, usize); 2] = [
    ("paper-circle", 1.0006849, 10_667),
    ("paper-ellipse", 1.0014945, 13_206),
];
/// Errors below this are drawn at it on the log axes (an exact 0 means the iterate is the
/// reference's own).
const ERROR_FLOOR: f64 = 1e-14;

/// How much to run.
struct Mode {
    quick: bool,
    repeats: usize,
    cg_cap: usize,
    paper_cap: usize,
    scenes: Vec<&'static str>,
    newton_from_cone: bool,
    resolutions: Vec<(usize, usize)>,
    scaling: Vec<usize>,
    scaling_repeats: usize,
    fmu_instances: usize,
    warm_steps: usize,
    unchanged_steps: usize,
}

impl Mode {
    fn from_env() -> Mode {
        let quick = common::quick();
        let mut mode = if quick {
            Mode {
                quick,
                repeats: 3,
                cg_cap: 200,
                paper_cap: 400,
                scenes: vec!["paper-circle"],
                newton_from_cone: false,
                resolutions: vec![(25, 13), (50, 26), (100, 52)],
                scaling: vec![32, 45, 64, 90, 128, 200],
                scaling_repeats: 1,
                fmu_instances: 2,
                warm_steps: 6,
                unchanged_steps: 200,
            }
        } else {
            Mode {
                quick,
                repeats: 5,
                cg_cap: 10_000,
                paper_cap: 40_000,
                scenes: vec!["paper-circle", "paper-ellipse"],
                newton_from_cone: true,
                resolutions: vec![(25, 13), (50, 26), (100, 52), (200, 104)],
                scaling: vec![32, 45, 64, 90, 128, 180, 256, 316],
                scaling_repeats: 3,
                fmu_instances: 5,
                warm_steps: 20,
                unchanged_steps: 1000,
            }
        };
        mode.repeats = env_usize("CODEND_BENCH_REPEATS", mode.repeats).max(1);
        mode.cg_cap = env_usize("CODEND_BENCH_CG_ITERATIONS", mode.cg_cap);
        mode.paper_cap = env_usize("CODEND_BENCH_PAPER_CG_ITERATIONS", mode.paper_cap);
        if let Ok(names) = std::env::var("CODEND_BENCH_SCENES") {
            let chosen: Vec<&'static str> = ["paper-circle", "paper-ellipse"]
                .into_iter()
                .filter(|n| names.split(',').any(|m| m.trim() == *n))
                .collect();
            if !chosen.is_empty() {
                mode.scenes = chosen;
            }
        }
        mode
    }
}

// ---------------------------------------------------------------------------------------
// The quantities compared with the reference.

/// What a user reads off an iterate.
#[derive(Clone, Copy, Debug)]
struct Answer {
    /// Cod-end node position, m.
    codend: Vector3<f64>,
    /// Force of the net on the opening, N.
    force: Vector3<f64>,
    max_stretch: f64,
    /// Largest nodal residual force, N.
    residual: f64,
}

/// Differences from the reference (Euclidean norms for vectors).
#[derive(Clone, Copy, Debug)]
struct Errors {
    codend: f64,
    force: f64,
    max_stretch: f64,
    residual: f64,
}

impl Answer {
    fn errors(&self, reference: &Answer) -> Errors {
        Errors {
            codend: (self.codend - reference.codend).norm(),
            force: (self.force - reference.force).norm(),
            max_stretch: (self.max_stretch - reference.max_stretch).abs(),
            residual: self.residual,
        }
    }
}

/// A cod-end under given inputs: the net (fixed knots on the opening), law and loads.
struct Problem {
    net: Net,
    law: TwineLaw,
    load_model: LoadModel,
    radial: Vec<Vector3<f64>>,
    flow: Vector3<f64>,
    /// Opening size (a, b), m.
    size: (f64, f64),
    codend_node: usize,
    loads: Vec<Vector3<f64>>,
}

fn codend_spec(config: &SceneConfig) -> CodendSpec {
    match &config.net {
        NetSource::Codend(spec) => *spec,
        _ => panic!("the benchmark scenes are generated cod-ends"),
    }
}

impl Problem {
    fn new(config: &SceneConfig) -> Problem {
        let codend = Codend::new(codend_spec(config), config.opening).expect("valid cod-end");
        let radial: Vec<_> = (0..codend.net.nodes.len())
            .map(|i| codend.radial_direction(i))
            .collect();
        let flow = Vector3::from(config.flow);
        let mut loads = vec![Vector3::zeros(); radial.len()];
        config
            .loads
            .nodal_loads(&codend.net, &radial, flow, &mut loads);
        Problem {
            size: config.opening.size(),
            codend_node: codend.codend_node,
            net: codend.net,
            law: config.law.clone(),
            load_model: config.loads,
            radial,
            flow,
            loads,
        }
    }

    fn energy(&self) -> TotalEnergy {
        TotalEnergy::new(&self.net, self.law.clone(), SlackStiffness::default())
    }

    fn answer(&self, positions: &[Vector3<f64>], residual: f64) -> Answer {
        let forces = NetForces::compute(&self.net, &self.law, positions);
        Answer {
            codend: positions[self.codend_node],
            force: forces.opening_force,
            max_stretch: forces.max_stretch,
            residual,
        }
    }

    fn applied_load(&self) -> Vector3<f64> {
        self.loads
            .iter()
            .zip(&self.net.fixed)
            .filter(|(_, &f)| !f)
            .map(|(f, _)| f)
            .sum()
    }
}

// ---------------------------------------------------------------------------------------
// One instrumented run: the iterate at each tolerance, from a single minimisation.

#[derive(Clone, Copy, Debug)]
struct Point {
    /// Time from the start of the run, s (bookkeeping subtracted).
    seconds: f64,
    iteration: usize,
    answer: Answer,
}

#[derive(Clone, Debug)]
struct Run {
    /// Where the residual first reached each tolerance (None: never).
    reached: [Option<Point>; LEVELS],
    /// The starting point.
    start: Point,
    /// Where the run stopped.
    end: Point,
    termination: Termination,
}

#[derive(Default)]
struct TrackState {
    /// Bookkeeping time to subtract, s.
    overhead: f64,
    /// First tolerance not reached yet.
    next: usize,
    reached: [Option<Point>; LEVELS],
    start: Option<Point>,
    /// Evaluated points of the current iteration whose residual reaches `TOLERANCES[next]`:
    /// (value, residual, x). The accepted point is one of them, identified by its value and
    /// residual, which the solver reports bit for bit.
    candidates: Vec<(f64, f64, Vec<f64>)>,
    spare: Vec<Vec<f64>>,
    evaluations: usize,
}

struct Tracker<'a> {
    problem: &'a Problem,
    energy: &'a TotalEnergy,
    start: Instant,
    state: RefCell<TrackState>,
}

impl<'a> Tracker<'a> {
    /// Times from `start`, minus `untimed` seconds already spent on work the library would not
    /// do (a duplicate of a structure the scene built).
    fn new(problem: &'a Problem, energy: &'a TotalEnergy, start: Instant, untimed: f64) -> Self {
        Tracker {
            problem,
            energy,
            start,
            state: RefCell::new(TrackState {
                overhead: untimed,
                ..Default::default()
            }),
        }
    }

    fn seconds(&self, now: Instant, s: &TrackState) -> f64 {
        (now - self.start).as_secs_f64() - s.overhead
    }

    fn answer(&self, z: &[f64], residual: f64) -> Answer {
        let mut positions = Vec::new();
        self.energy.positions(z, &mut positions);
        self.problem.answer(&positions, residual)
    }

    /// Called after every value-and-gradient evaluation.
    fn evaluated(&self, x: &[f64], value: f64, grad: &[f64]) {
        let now = Instant::now();
        let mut s = self.state.borrow_mut();
        let residual = TotalEnergy::max_nodal_force(grad);
        if s.next < LEVELS && residual <= TOLERANCES[s.next] {
            let mut buffer = s.spare.pop().unwrap_or_default();
            buffer.clear();
            buffer.extend_from_slice(x);
            s.candidates.push((value, residual, buffer));
        }
        s.evaluations += 1;
        if s.evaluations == 1 {
            // The starting point: tolerances it already meets stop the solver right here.
            s.start = Some(Point {
                seconds: self.seconds(now, &s),
                iteration: 0,
                answer: self.answer(x, residual),
            });
            self.accepted(&mut s, now, 0, value, residual);
        }
        s.overhead += now.elapsed().as_secs_f64();
    }

    /// Called once per iteration with the accepted point.
    fn progress(&self, p: Progress) {
        let now = Instant::now();
        let mut s = self.state.borrow_mut();
        self.accepted(&mut s, now, p.iteration, p.value, p.residual);
        s.overhead += now.elapsed().as_secs_f64();
    }

    fn accepted(
        &self,
        s: &mut TrackState,
        now: Instant,
        iteration: usize,
        value: f64,
        residual: f64,
    ) {
        if s.next < LEVELS && residual <= TOLERANCES[s.next] {
            let seconds = self.seconds(now, s);
            let i = s
                .candidates
                .iter()
                .position(|c| {
                    c.0.to_bits() == value.to_bits() && c.1.to_bits() == residual.to_bits()
                })
                .expect("the accepted point is one of the evaluated ones");
            let answer = self.answer(&s.candidates[i].2, residual);
            while s.next < LEVELS && residual <= TOLERANCES[s.next] {
                let k = s.next;
                s.reached[k] = Some(Point {
                    seconds,
                    iteration,
                    answer,
                });
                s.next += 1;
            }
        }
        let done = std::mem::take(&mut s.candidates);
        s.spare.extend(done.into_iter().map(|c| c.2));
    }
}

/// The energy as the solvers see it, reporting each evaluation to the tracker.
struct Tracked<'t, 'a>(&'t Tracker<'a>);

impl Objective for Tracked<'_, '_> {
    fn dim(&self) -> usize {
        self.0.energy.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.energy.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let value = self.0.energy.value_gradient(x, grad);
        self.0.evaluated(x, value, grad);
        value
    }
    fn residual(&self, grad: &[f64]) -> f64 {
        TotalEnergy::max_nodal_force(grad)
    }
    fn value_offset(&self) -> f64 {
        self.0.energy.value_offset()
    }
}

impl SparseHessian for Tracked<'_, '_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        let p = self.0.energy.pattern();
        (&p.col_ptr, &p.row_idx)
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.energy.hessian_values(x, values)
    }
    // Every method of the trait goes to the library's adaptor: a default left in place here
    // would make these runs differ from the scene's.
    fn set_regularisation(&mut self, scale: f64) {
        EnergyObjective(self.0.energy).set_regularisation(scale)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Method {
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
    fn is_newton(self) -> bool {
        matches!(self, Method::Newton | Method::NewtonNoLag)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Start {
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
fn cold_run(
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

/// The warm-start guess of `Scene::update` (src/scene/geometry.rs `warm_start`): the previous
/// equilibrium, y and z scaled by a factor blending from the opening's ratio at x = 0 to 1 at
/// the far end, the fixed knots on the new opening.
fn warm_start(previous: &[Vector3<f64>], from: (f64, f64), target: &Problem) -> Vec<Vector3<f64>> {
    let mut out = previous.to_vec();
    let to = target.size;
    if to != from {
        let (ra, rb) = (to.0 / from.0, to.1 / from.1);
        let length = previous.iter().map(|p| p.x).fold(0.0, f64::max);
        for (p, _) in out.iter_mut().zip(&target.net.fixed).filter(|(_, &f)| !f) {
            let w = if length > 0.0 {
                (1.0 - p.x / length).clamp(0.0, 1.0)
            } else {
                1.0
            };
            p.y *= 1.0 + (ra - 1.0) * w;
            p.z *= 1.0 + (rb - 1.0) * w;
        }
    }
    for (i, p) in out.iter_mut().enumerate() {
        if target.net.fixed[i] {
            *p = target.net.nodes[i];
        }
    }
    out
}

/// A warm run: the time includes the warm-start guess, the loads at the new inputs and the
/// solve — what `Scene::update` does. `newton` is the workspace as the scene holds it.
fn warm_run(
    base: &[Vector3<f64>],
    base_size: (f64, f64),
    target: &Problem,
    energy: &mut TotalEnergy,
    method: Method,
    newton: Option<&mut Newton>,
    cg_cap: usize,
) -> Run {
    let t0 = Instant::now();
    let guess = warm_start(base, base_size, target);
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
fn solved_workspace(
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
fn median_run(runs: Vec<Run>) -> Run {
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

struct Reference {
    answer: Answer,
    termination: Termination,
    iterations: usize,
}

/// Newton from `guess` to [`REFERENCE_TOLERANCE`] (or as far as rounding lets it go).
fn solve_reference(problem: &Problem, guess: &[Vector3<f64>]) -> Reference {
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

fn guess_of(config: &SceneConfig) -> Vec<Vector3<f64>> {
    Scene::unsolved(config, None)
        .expect("scene builds")
        .positions()
        .to_vec()
}

// ---------------------------------------------------------------------------------------
// Tables and plots.

fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_finite() {
        format!("{v:.1e}")
    } else {
        "-".into()
    }
}

fn tolerance_range(a: usize, b: usize) -> String {
    if a == b {
        format!("{:.0e}", TOLERANCES[a])
    } else {
        format!("{:.0e} … {:.0e}", TOLERANCES[a], TOLERANCES[b])
    }
}

fn stop_reason(run: &Run) -> String {
    match run.termination {
        Termination::MaxIterations => "iteration cap".into(),
        Termination::EnergyStagnation => "the paper's rule".into(),
        t => t.to_string(),
    }
}

/// Rows of one method: consecutive tolerances met by the same iterate are one row.
fn method_rows(md: &mut String, label: &str, run: &Run, reference: &Answer) {
    if run.reached[0].is_none_or(|p| p.iteration > 0) {
        let e = run.start.answer.errors(reference);
        writeln!(
            md,
            "| {label} | (start) | {:.4} | 0 | {} | {} | {} | {} |",
            run.start.seconds,
            sci(e.residual),
            sci(e.codend),
            sci(e.force),
            sci(e.max_stretch)
        )
        .unwrap();
    }
    let mut k = 0;
    while k < LEVELS {
        let Some(p) = run.reached[k] else {
            let e = run.end.answer.errors(reference);
            writeln!(
                md,
                "| {label} | {} | not reached: {} after {} iterations, {:.3} s | | {} | {} | {} | {} |",
                tolerance_range(k, LEVELS - 1),
                stop_reason(run),
                run.end.iteration,
                run.end.seconds,
                sci(e.residual),
                sci(e.codend),
                sci(e.force),
                sci(e.max_stretch)
            )
            .unwrap();
            break;
        };
        let mut last = k;
        while last + 1 < LEVELS && run.reached[last + 1].is_some_and(|q| q.iteration == p.iteration)
        {
            last += 1;
        }
        let e = p.answer.errors(reference);
        writeln!(
            md,
            "| {label} | {} | {:.4} | {} | {} | {} | {} | {} |",
            tolerance_range(k, last),
            p.seconds,
            p.iteration,
            sci(e.residual),
            sci(e.codend),
            sci(e.force),
            sci(e.max_stretch)
        )
        .unwrap();
        k = last + 1;
    }
}

struct Case {
    title: String,
    short: &'static str,
    runs: Vec<(String, Run)>,
    reference: Answer,
}

fn case_table(md: &mut String, case: &Case) {
    writeln!(
        md,
        "#### {}\n\n| method | tolerance N | time s | iterations | residual N | cod-end error m | opening-force error N | max-stretch error |\n|---|---|---|---|---|---|---|---|",
        case.title
    )
    .unwrap();
    for (label, run) in &case.runs {
        method_rows(md, label, run, &case.reference);
    }
    writeln!(md).unwrap();
}

/// A method's curve: (cod-end error, time) at each distinct iterate reaching a tolerance, and
/// the stopping point if it never reached the smallest tolerance.
fn curve(run: &Run, reference: &Answer, label: &str, color: usize, marker: Marker) -> Series {
    let mut points = Vec::new();
    let mut last_iteration = None;
    for p in run.reached.iter().flatten() {
        if Some(p.iteration) == last_iteration {
            continue;
        }
        last_iteration = Some(p.iteration);
        let e = p.answer.errors(reference).codend.max(ERROR_FLOOR);
        points.push((e, p.seconds.max(1e-6)));
    }
    let end = run.reached[LEVELS - 1].is_none().then(|| {
        (
            run.end.answer.errors(reference).codend.max(ERROR_FLOOR),
            run.end.seconds.max(1e-6),
        )
    });
    let highlight = run.reached[DEFAULT_LEVEL].map(|p| {
        (
            p.answer.errors(reference).codend.max(ERROR_FLOOR),
            p.seconds.max(1e-6),
        )
    });
    Series {
        label: label.to_string(),
        color: PALETTE[color % PALETTE.len()],
        marker,
        points,
        end,
        highlight,
    }
}

const MARKERS: [Marker; 3] = [Marker::Circle, Marker::Square, Marker::Triangle];

fn work_precision_plot(scene: &str, cases: &[Case], quick: bool) -> String {
    let panels: Vec<Panel> = cases
        .iter()
        .map(|case| Panel {
            title: case.short.to_string(),
            x_label: "cod-end position error vs reference, m".into(),
            y_label: "wall time, s".into(),
            series: case
                .runs
                .iter()
                .enumerate()
                .map(|(i, (label, run))| curve(run, &case.reference, label, i, MARKERS[i % 3]))
                .collect(),
        })
        .collect();
    let name = format!("work-precision-{scene}.png");
    let title = format!(
        "{scene}: time against cod-end error as the tolerance tightens 1e-1 … 1e-10 N (ring: 1e-6 N; ×: stopped by the cap; errors < {ERROR_FLOOR:.0e} m drawn at it){}",
        if quick { " — quick mode" } else { "" }
    );
    plot::write_log_log(
        &common::plot_dir().join(&name),
        &title,
        &panels,
        cases.len(),
        (620, 520),
    )
    .expect("work-precision plot");
    name
}

// ---------------------------------------------------------------------------------------
// The sections.

/// Work-precision of one scene: cold and warm cases, and the paper's stopping rule.
fn scene_section(md: &mut String, headline: &mut Vec<String>, name: &str, mode: &Mode) {
    let config = SceneConfig::builtin(name).expect("built-in scene");
    let problem = Problem::new(&config);
    let guess = guess_of(&config);
    let reference = solve_reference(&problem, &guess);
    eprintln!("{name}: reference at {:.1e} N", reference.answer.residual);

    // Warm targets.
    let mut flow_config = config.clone();
    flow_config.flow = [FLOW_CHANGE * config.flow[0], config.flow[1], config.flow[2]];
    let (a, b) = config.opening.size();
    let mut opening_config = config.clone();
    opening_config.opening = config
        .opening
        .with_size(OPENING_CHANGE * a, OPENING_CHANGE * b);
    let targets = [
        (
            "warm: flow +5 %",
            "warm start after a 5 % flow change",
            Problem::new(&flow_config),
            &flow_config,
        ),
        (
            "warm: opening +2 %",
            "warm start after a 2 % opening change",
            Problem::new(&opening_config),
            &opening_config,
        ),
    ];

    let mut cases = Vec::new();
    // Cold.
    let mut methods = vec![
        ("Newton (codend default)", Method::Newton, Start::Guess),
        (
            "Newton, refactorise every step",
            Method::NewtonNoLag,
            Start::Guess,
        ),
        ("PR-CG from the sector guess", Method::Cg, Start::Guess),
        (
            "the paper's method: PR-CG from the cone, its stopping rule",
            Method::PaperCg,
            Start::Cone,
        ),
    ];
    if mode.newton_from_cone {
        methods.push(("Newton from the cone", Method::Newton, Start::Cone));
    }
    let mut runs = Vec::new();
    let mut paper_run = None;
    for (label, method, start) in methods {
        let repeats = if !method.is_newton() { 1 } else { mode.repeats };
        let r = median_run(
            (0..repeats)
                .map(|_| {
                    let cap = if method == Method::PaperCg {
                        mode.paper_cap
                    } else {
                        mode.cg_cap
                    };
                    cold_run(&config, &problem, method, start, cap)
                })
                .collect(),
        );
        eprintln!(
            "{name} cold {label}: {} iterations, {:.3} s",
            r.end.iteration, r.end.seconds
        );
        if method == Method::PaperCg {
            paper_run = Some(r.clone());
        }
        runs.push((label.to_string(), r));
    }
    cases.push(Case {
        title: format!("{name}, cold start (time includes building the net and the start)"),
        short: "cold start",
        runs,
        reference: reference.answer,
    });

    // Warm: every run starts from the same base equilibrium and, for Newton, from the workspace
    // a scene holds after solving it (rebuilt for each run).
    let mut base_energy = problem.energy();
    let (_, base, base_report) =
        solved_workspace(&problem, &guess, &mut base_energy, TOLERANCES[LEVELS - 1]);
    let mut scene_check = Vec::new();
    for (short, title, target, target_config) in &targets {
        let target_reference = solve_reference(target, &guess_of(target_config));
        let mut runs = Vec::new();
        for (label, method) in [
            ("Newton (codend default)", Method::Newton),
            ("Newton, refactorise every step", Method::NewtonNoLag),
            ("PR-CG", Method::Cg),
        ] {
            let repeats = if !method.is_newton() { 1 } else { mode.repeats };
            let mut repeated = Vec::new();
            for _ in 0..repeats {
                let mut energy = problem.energy();
                let mut newton = method.is_newton().then(|| {
                    solved_workspace(&problem, &guess, &mut energy, TOLERANCES[LEVELS - 1]).0
                });
                repeated.push(warm_run(
                    &base,
                    problem.size,
                    target,
                    &mut energy,
                    method,
                    newton.as_mut(),
                    mode.cg_cap,
                ));
            }
            let r = median_run(repeated);
            eprintln!(
                "{name} {short} {label}: {} iterations, {:.3} s",
                r.end.iteration, r.end.seconds
            );
            runs.push((label.to_string(), r));
        }
        // The same step through the library: Scene::update from a scene solved to 1e-10 N.
        let mut scene_config = config.clone();
        scene_config.solver.tolerance = TOLERANCES[LEVELS - 1];
        let ours = runs[0].1.reached[DEFAULT_LEVEL];
        let library = Scene::new(&scene_config, None).and_then(|mut scene| {
            scene.set_settings(SolverSettings {
                tolerance: TOLERANCES[DEFAULT_LEVEL],
                ..scene.settings()
            });
            scene.update(Inputs {
                flow: target.flow,
                opening_a: target.size.0,
                opening_b: target.size.1,
                ..scene.inputs()
            })
        });
        scene_check.push(match library {
            Ok(report) => format!(
                "{short}: `Scene::update` to 1e-6 N took {} iterations ({} factorisations) in \
                 {}; the emulation above reached 1e-6 N at iteration {} in {}.",
                report.iterations,
                report.factorisations,
                duration(report.seconds),
                ours.map_or("-".into(), |p| p.iteration.to_string()),
                ours.map_or("-".into(), |p| duration(p.seconds)),
            ),
            Err(e) => format!("{short}: the library path could not be checked: {e}"),
        });
        cases.push(Case {
            title: format!("{name}, {title}"),
            short,
            runs,
            reference: target_reference.answer,
        });
    }

    // Markdown.
    let plot_name = work_precision_plot(name, &cases, mode.quick);
    writeln!(
        md,
        "### {name} ({} nodes, {} unknowns)\n\n![work-precision {name}](docs/bench/{plot_name})\n\n\
         Reference: Newton from the sector guess to {:.0e} N: {} after {} iterations at a residual \
         of {:.1e} N; cod-end x = {:.9} m, opening force x = {:.6} N, max stretch = {:.9}. The \
         warm cases start from the equilibrium of a cold solve to 1e-10 N ({} Newton steps, \
         residual {:.1e} N; its workspace, with the factorisation of its last refactorising step, \
         is what the warm Newton runs start with — a scene initialised at 1e-6 N may have none, \
         see the FMU section) and are compared with the reference at their own inputs. PR-CG \
         runs are capped at {} iterations (the paper's method at {}) and run once; Newton times \
         are medians of {} runs.\n",
        problem.net.nodes.len(),
        3 * problem.net.fixed.iter().filter(|f| !**f).count(),
        REFERENCE_TOLERANCE,
        reference.termination,
        reference.iterations,
        reference.answer.residual,
        reference.answer.codend.x,
        reference.answer.force.x,
        reference.answer.max_stretch,
        base_report.iterations,
        base_report.residual,
        mode.cg_cap,
        mode.paper_cap,
        mode.repeats,
    )
    .unwrap();
    if reference.answer.residual > REFERENCE_TOLERANCE {
        writeln!(
            md,
            "**The reference did not reach {REFERENCE_TOLERANCE:.0e} N** (rounding): the smallest \
             residual reached, {:.1e} N, is used; errors below ~1e-10 are at its own accuracy.\n",
            reference.answer.residual
        )
        .unwrap();
    }
    if let Some(line) = independent_reference(name, &reference.answer) {
        writeln!(md, "{line}\n").unwrap();
    }
    for case in &cases {
        case_table(md, case);
    }
    writeln!(
        md,
        "Check of the warm-start emulation against the library path:\n\n- {}\n",
        scene_check.join("\n- ")
    )
    .unwrap();

    for case in &cases {
        let newton = case.runs[0].1.reached[DEFAULT_LEVEL];
        for (label, run) in &case.runs {
            let p = run.reached[DEFAULT_LEVEL];
            let (time, iterations, error, ratio) = match p {
                Some(p) => (
                    format!("{:.4}", p.seconds),
                    p.iteration.to_string(),
                    sci(p.answer.errors(&case.reference).codend),
                    newton.map_or("-".into(), |n| format!("{:.1}×", p.seconds / n.seconds)),
                ),
                None => (
                    format!(
                        "not reached ({:.1} s, {})",
                        run.end.seconds,
                        stop_reason(run)
                    ),
                    run.end.iteration.to_string(),
                    sci(run.end.answer.errors(&case.reference).codend),
                    "-".into(),
                ),
            };
            headline.push(format!(
                "| {name} | {} | {label} | {time} | {iterations} | {error} | {ratio} |",
                case.short
            ));
        }
    }

    let paper_run = paper_run.expect("the paper's method ran");
    paper_rule(md, name, &paper_run, &reference.answer, mode.paper_cap);
}

/// Compares the reference with the independent solver's (`../shared/reference`), if present.
fn independent_reference(name: &str, ours: &Answer) -> Option<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference/paper-scenes.json");
    let text = std::fs::read_to_string(path).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    let scene = json.get(name)?;
    let x = scene.get("codend")?.get(0)?.as_f64()?;
    let stretch = scene.get("max_stretch")?.as_f64()?;
    Some(format!(
        "Independent solver (Python/scipy Newton, `../shared/reference/paper-scenes.json`): \
         cod-end x differs by {:.1e} m, max stretch by {:.1e}.",
        (ours.codend.x - x).abs(),
        (ours.max_stretch - stretch).abs()
    ))
}

/// Where the paper's method (PR-CG from the cone, stopped when the relative energy change
/// averaged over the last 10 iterations falls below 1e-9) stops.
fn paper_rule(md: &mut String, name: &str, run: &Run, reference: &Answer, cap: usize) {
    let rule = PaperStoppingRule::default();
    let e = run.end.answer.errors(reference);
    let paper = PAPER_CG
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or("- | -".into(), |(_, s, i)| format!("{s:.7} | {i}"));
    writeln!(
        md,
        "#### {name}: the paper's stopping rule\n\n\
         The paper's method as above (PR-CG from the cone), stopped when the relative energy \
         change averaged over the last {} iterations is below {:.0e}, capped at {cap} \
         iterations; the paper reports its own iteration count and max stretch.\n\n\
         | stopped by | iterations | time s | residual N | cod-end error m | opening-force error N | max stretch | max-stretch error | paper's max stretch | paper's iterations |\n\
         |---|---|---|---|---|---|---|---|---|---|\n\
         | {} | {} | {:.2} | {} | {} | {} | {:.7} | {} | {paper} |\n",
        rule.window,
        rule.threshold,
        stop_reason_of(run.termination),
        run.end.iteration,
        run.end.seconds,
        sci(run.end.answer.residual),
        sci(e.codend),
        sci(e.force),
        run.end.answer.max_stretch,
        sci(e.max_stretch),
    )
    .unwrap();
}

fn stop_reason_of(t: Termination) -> String {
    match t {
        Termination::EnergyStagnation => "the paper's rule".into(),
        Termination::MaxIterations => "the cap (rule not met)".into(),
        t => t.to_string(),
    }
}

/// The same physical net at `n × m` meshes: N·l0 and M·l0 as on the paper net, loads per knot
/// ∝ l0² (netting area per knot), twine law ∝ l0 (tension per unit width of netting, hence the
/// stretch, independent of the mesh).
fn scaled_config(n: usize, m: usize) -> SceneConfig {
    let l0 = PAPER_MESH_SIDE * PAPER_MESHES_AROUND as f64 / n as f64;
    let scale = l0 / PAPER_MESH_SIDE;
    let mut config = SceneConfig::builtin("paper-circle").expect("built-in");
    config.net = NetSource::Codend(CodendSpec {
        meshes_around: n,
        meshes_along: m,
        mesh_side: l0,
    });
    config.law = TwineLaw {
        k: config.law.k.iter().map(|k| k * scale).collect(),
    };
    if let LoadModel::Paper {
        drag_per_knot,
        lift_per_knot,
        reference_speed,
    } = config.loads
    {
        config.loads = LoadModel::Paper {
            drag_per_knot: drag_per_knot * scale * scale,
            lift_per_knot: lift_per_knot * scale * scale,
            reference_speed,
        };
    }
    config
}

fn resolution_section(md: &mut String, mode: &Mode) {
    struct Level {
        n: usize,
        m: usize,
        nodes: usize,
        applied: f64,
        reference: Answer,
        run: Run,
    }
    let mut levels = Vec::new();
    for &(n, m) in &mode.resolutions {
        let config = scaled_config(n, m);
        let problem = Problem::new(&config);
        let reference = solve_reference(&problem, &guess_of(&config)).answer;
        let repeats = if problem.net.nodes.len() > 50_000 {
            mode.repeats.min(3)
        } else {
            mode.repeats
        };
        let run = median_run(
            (0..repeats)
                .map(|_| cold_run(&config, &problem, Method::Newton, Start::Guess, 0))
                .collect(),
        );
        eprintln!("resolution {n}×{m}: {:.3} s", run.end.seconds);
        levels.push(Level {
            n,
            m,
            nodes: problem.net.nodes.len(),
            applied: problem.applied_load().x,
            reference,
            run,
        });
    }
    let finest = levels.last().expect("a resolution").reference;
    let (fn_, fm) = (levels.last().unwrap().n, levels.last().unwrap().m);
    let mut x_series = Vec::new();
    let mut drag_series = Vec::new();
    let mut rows = String::new();
    for (i, level) in levels.iter().enumerate() {
        let label = format!("{}×{} ({} nodes)", level.n, level.m, level.nodes);
        let mut xs = Vec::new();
        let mut ds = Vec::new();
        let mut last = None;
        let at_default = level.run.reached[DEFAULT_LEVEL];
        for p in level.run.reached.iter().flatten() {
            if Some(p.iteration) == last {
                continue;
            }
            last = Some(p.iteration);
            let t = p.seconds.max(1e-6);
            xs.push((
                (p.answer.codend.x - finest.codend.x).abs().max(ERROR_FLOOR),
                t,
            ));
            ds.push((
                (p.answer.force.x - finest.force.x).abs().max(ERROR_FLOOR),
                t,
            ));
        }
        // Time on the x axis: swap.
        let swap = |v: Vec<(f64, f64)>| v.into_iter().map(|(e, t)| (t, e)).collect::<Vec<_>>();
        let highlight = |error: &dyn Fn(&Answer) -> f64| {
            at_default.map(|p| (p.seconds.max(1e-6), error(&p.answer).max(ERROR_FLOOR)))
        };
        let x_error = |a: &Answer| (a.codend.x - finest.codend.x).abs();
        let drag_error = |a: &Answer| (a.force.x - finest.force.x).abs();
        for (series, pts, ring) in [
            (&mut x_series, xs, highlight(&x_error)),
            (&mut drag_series, ds, highlight(&drag_error)),
        ] {
            series.push(Series {
                label: label.clone(),
                color: PALETTE[i % PALETTE.len()],
                marker: MARKERS[i % 3],
                points: swap(pts),
                end: None,
                highlight: ring,
            });
        }
        let p = level.run.reached[DEFAULT_LEVEL];
        let r = &level.reference;
        writeln!(
            rows,
            "| {}×{} | {:.4} | {} | {} | {:.6} | {} | {:.4} | {} | {:.4} | {:.7} | {} |",
            level.n,
            level.m,
            PAPER_MESH_SIDE * PAPER_MESHES_AROUND as f64 / level.n as f64,
            level.nodes,
            p.map_or("-".into(), |p| format!(
                "{:.4} ({} it)",
                p.seconds, p.iteration
            )),
            r.codend.x,
            sci((r.codend.x - finest.codend.x).abs()),
            r.force.x,
            sci((r.force.x - finest.force.x).abs()),
            level.applied,
            r.max_stretch,
            sci((r.max_stretch - finest.max_stretch).abs()),
        )
        .unwrap();
    }
    let panels = vec![
        Panel {
            title: "cod-end position".into(),
            x_label: "cold solve time, s".into(),
            y_label: format!("|cod-end x − {fn_}×{fm} net|, m"),
            series: x_series,
        },
        Panel {
            title: "drag (force on the opening)".into(),
            x_label: "cold solve time, s".into(),
            y_label: format!("|drag − {fn_}×{fm} net|, N"),
            series: drag_series,
        },
    ];
    let name = "resolution.png";
    plot::write_log_log(
        &common::plot_dir().join(name),
        &format!(
            "Same net, coarser meshes: error against the {fn_}×{fm} net vs cold solve time (ring: 1e-6 N){}",
            if mode.quick { " — quick mode" } else { "" }
        ),
        &panels,
        2,
        (700, 540),
    )
    .expect("resolution plot");
    writeln!(
        md,
        "## Resolution: the same physical net at coarser and finer meshes\n\n\
         ![resolution](docs/bench/{name})\n\n\
         Scaling from the paper net (N = {PAPER_MESHES_AROUND}, M = {PAPER_MESHES_ALONG}, l0 = \
         {PAPER_MESH_SIDE} m) to N × M meshes: l0 = {:.0} m / N, so N·l0 = 5 m (the \
         circumference of the unstretched net) and M·l0 = 2.6 m (its length) stay fixed; the \
         opening is the same 0.8 m circle. Loads per knot ∝ l0² (each knot carries the flow load \
         of the netting area around it, so the total load stays the same up to the fixed first \
         row); the twine law k_p ∝ l0 (a twine of a coarse net stands for l0/l0_paper parallel \
         twines, so the tension per unit width of netting, and with it every stretch, does not \
         depend on the mesh). Each net is solved cold with codend's default Newton; errors are \
         against the reference equilibrium (1e-11 N) of the {fn_}×{fm} net; the curves flatten \
         at the discretisation error.\n\n\
         With the paper's dead loads the drag at equilibrium *is* the applied load: its \
         difference between meshes is only how much load the fixed first row (N knots, no load) \
         takes away, a fraction ≈ 1/(2M) — no solve is needed to know it, and it can be \
         corrected by scaling the per-knot loads. What the mesh changes is the shape.\n\n\
         | mesh | l0 m | nodes | cold time to 1e-6 N s | cod-end x m | error m | drag N | error N | applied load N | max stretch | error |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n{rows}",
        PAPER_MESH_SIDE * PAPER_MESHES_AROUND as f64,
    )
    .unwrap();
}

fn scaling_section(md: &mut String, mode: &Mode) {
    let mut rows = String::new();
    let mut total = Vec::new();
    let mut solve = Vec::new();
    let mut step = Vec::new();
    for &n in &mode.scaling {
        let m =
            ((PAPER_MESHES_ALONG as f64 / PAPER_MESHES_AROUND as f64) * n as f64).round() as usize;
        let config = scaled_config(n, m);
        let mut times = Vec::new();
        let mut solves = Vec::new();
        let mut steps = Vec::new();
        let mut last = None;
        for _ in 0..mode.scaling_repeats {
            let t = Instant::now();
            let mut scene = Scene::new(&config, None).expect("scaled net solves");
            times.push(t.elapsed().as_secs_f64());
            let cold = scene.last_report();
            solves.push(cold.seconds);
            let inputs = Inputs {
                flow: Vector3::new(FLOW_CHANGE * config.flow[0], 0.0, 0.0),
                ..scene.inputs()
            };
            let t = Instant::now();
            let warm = scene.update(inputs).expect("warm step");
            steps.push(t.elapsed().as_secs_f64());
            last = Some((scene, cold, warm));
        }
        let (scene, r, w) = last.expect("ran");
        let nodes = scene.net().nodes.len();
        let (t, s, u) = (median(times), median(solves), median(steps));
        eprintln!("scaling {n}×{m}: {nodes} nodes, {t:.3} s");
        total.push((nodes as f64, t));
        solve.push((nodes as f64, s));
        step.push((nodes as f64, u));
        writeln!(
            rows,
            "| {n}×{m} | {nodes} | {} | {:.4} | {:.4} | {:.4} | {} / {} | {} | {:.4} | {} / {} |",
            3 * scene.net().free_count(),
            t,
            t - s,
            s,
            r.iterations,
            r.factorisations,
            sci(r.residual),
            u,
            w.iterations,
            w.factorisations,
        )
        .unwrap();
    }
    let fit = |v: &[(f64, f64)]| {
        let pts: Vec<(f64, f64)> = v.iter().map(|(n, t)| (n.log10(), t.log10())).collect();
        let k = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let slope = sxy / sxx;
        (slope, my - slope * mx)
    };
    let guess: Vec<(f64, f64)> = total
        .iter()
        .zip(&solve)
        .map(|(t, s)| (t.0, (t.1 - s.1).max(1e-6)))
        .collect();
    let (p_total, c_total) = fit(&total);
    let (p_solve, c_solve) = fit(&solve);
    let (p_guess, c_guess) = fit(&guess);
    let (p_step, c_step) = fit(&step);
    let line = |p: f64, c: f64| {
        let (a, b) = (total[0].0, total[total.len() - 1].0);
        vec![
            (a, 10f64.powf(c + p * a.log10())),
            (b, 10f64.powf(c + p * b.log10())),
        ]
    };
    let light = |c: plot::RGBColor| {
        plot::RGBColor(
            ((c.0 as u16 + 2 * 255) / 3) as u8,
            ((c.1 as u16 + 2 * 255) / 3) as u8,
            ((c.2 as u16 + 2 * 255) / 3) as u8,
        )
    };
    let mut series = Vec::new();
    for (label, color, marker, points, (p, c)) in [
        (
            "cold solve (Scene::new)",
            PALETTE[0],
            Marker::Circle,
            &total,
            (p_total, c_total),
        ),
        (
            "of which Newton solve",
            PALETTE[1],
            Marker::Square,
            &solve,
            (p_solve, c_solve),
        ),
        (
            "of which net + initial guess",
            PALETTE[2],
            Marker::Triangle,
            &guess,
            (p_guess, c_guess),
        ),
        (
            "then a warm step, flow +5 % (Scene::update)",
            PALETTE[4],
            Marker::Circle,
            &step,
            (p_step, c_step),
        ),
    ] {
        series.push(Series {
            label: label.into(),
            color,
            marker,
            points: points.clone(),
            end: None,
            highlight: None,
        });
        series.push(Series {
            label: format!("  fit: ∝ nodes^{p:.2}"),
            color: light(color),
            marker: Marker::None,
            points: line(p, c),
            end: None,
            highlight: None,
        });
    }
    let slope = |v: &[(f64, f64)]| {
        let (a, b) = (v[v.len() - 2], v[v.len() - 1]);
        (b.1 / a.1).log10() / (b.0 / a.0).log10()
    };
    let (q_total, q_solve, q_guess, q_step) =
        (slope(&total), slope(&solve), slope(&guess), slope(&step));
    let name = "scaling.png";
    plot::write_log_log(
        &common::plot_dir().join(name),
        &format!(
            "Cold solve and a warm step vs net size (circle, 1e-6 N){}",
            if mode.quick { " — quick mode" } else { "" }
        ),
        &[Panel {
            title: "log-log, least-squares fit".into(),
            x_label: "nodes".into(),
            y_label: "wall time, s".into(),
            series,
        }],
        1,
        (1000, 600),
    )
    .expect("scaling plot");
    writeln!(
        md,
        "## Scaling: cold solve time against node count\n\n![scaling](docs/bench/{name})\n\n\
         The circle net of the resolution study at N × round(0.52 N) meshes, solved cold by \
         `Scene::new` at the default tolerance (1e-6 N), then moved by one warm step (flow +5 %, \
         `Scene::update`); medians of {} runs. \"net + guess\" is building the net and the \
         sector initial guess (`Scene::new` minus its solve), \"solve\" the Newton solve \
         (symbolic analysis included). When the guess already meets the tolerance (0 \
         iterations) the cold solve measures the guess alone; the warm step, which then has no \
         factorisation to reuse, shows how one Newton step (one numeric factorisation) scales. \
         Fitted exponents (least squares on log time vs log nodes): cold solve \
         **{p_total:.2}**, Newton solve **{p_solve:.2}**, net + guess **{p_guess:.2}**, warm \
         step **{p_step:.2}**; between the two largest nets: {q_total:.2}, {q_solve:.2}, \
         {q_guess:.2} and {q_step:.2}.\n\n\
         | mesh | nodes | unknowns | cold s | net + guess s | solve s | iterations / factorisations | residual N | warm step s | iterations / factorisations |\n\
         |---|---|---|---|---|---|---|---|---|---|\n{rows}",
        mode.scaling_repeats
    )
    .unwrap();
}

/// The one-sector problem of the initial guess, as the solvers see it (as src/scene/initial.rs).
struct Sector<'a>(&'a AxisymmetricCodend);

impl Objective for Sector<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        self.0.value_gradient(x, g)
    }
    fn residual(&self, g: &[f64]) -> f64 {
        self.0.max_knot_force(g)
    }
}

impl SparseHessian for Sector<'_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        self.0.pattern()
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.hessian_values(x, values)
    }
}

/// The sector solve of the initial guess on its own (1e-9 N, from its cone), s.
fn sector_solve(config: &SceneConfig) -> f64 {
    let codend = Codend::new(codend_spec(config), config.opening).expect("cod-end");
    let points = codend.opening_positions();
    let perimeter: f64 = (0..points.len())
        .map(|c| (points[(c + 1) % points.len()] - points[c]).norm())
        .sum();
    // As src/scene/initial.rs: a circle's own radius, else the equal-perimeter circle's.
    let radius = match config.opening {
        codend::net::Opening::Ellipse { a, b } if a == b => a,
        _ => perimeter / (2.0 * std::f64::consts::PI),
    };
    let (axial, radial) = match config.loads {
        LoadModel::Paper {
            drag_per_knot,
            lift_per_knot,
            reference_speed,
        } => {
            let s = (Vector3::from(config.flow).norm() / reference_speed).powi(2);
            (drag_per_knot * s, lift_per_knot * s)
        }
        _ => panic!("the benchmark uses the paper's loads"),
    };
    let t = Instant::now();
    let problem = AxisymmetricCodend::new(
        codend.spec.meshes_around,
        codend.spec.rows(),
        codend.spec.mesh_side,
        radius,
        config.law.clone(),
        axial,
        radial,
    );
    let mut z = problem.cone(CONE_STRETCH);
    let mut sector = Sector(&problem);
    let mut newton = Newton::new(&sector).expect("sector pattern");
    let params = NewtonParams {
        tolerance: 1e-9,
        max_iterations: 500,
        ..Default::default()
    };
    let report = newton.minimise(&mut sector, &mut z, &params, |_| {});
    assert!(
        report.termination.converged(),
        "sector solve: {}",
        report.termination
    );
    t.elapsed().as_secs_f64()
}

/// Where the time of a cold solve and of a warm step goes on the paper circle, and the lower
/// bounds that follow: the pieces timed one by one through the public API.
fn profile_section(md: &mut String, mode: &Mode) {
    let repeats = if mode.quick { 3 } else { 9 };
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let problem = Problem::new(&config);
    let time = |f: &mut dyn FnMut()| {
        median(
            (0..repeats)
                .map(|_| {
                    let t = Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let spec = codend_spec(&config);
    let net_build = time(&mut || {
        Codend::new(spec, config.opening).expect("cod-end");
    });
    let unsolved = time(&mut || {
        Scene::unsolved(&config, None).expect("scene");
    });
    let energy_build = time(&mut || {
        problem.energy();
    });
    let sector = median((0..repeats).map(|_| sector_solve(&config)).collect());
    let guess = guess_of(&config);
    let mut energy = problem.energy();
    energy.set_reference(&guess);
    energy.set_loads(&problem.loads);
    let z = vec![0.0; energy.dim()];
    let mut grad = vec![0.0; energy.dim()];
    let gradient = time(&mut || {
        energy.value_gradient(&z, &mut grad);
    });
    let pattern = energy.pattern().clone();
    let mut values = vec![0.0; pattern.row_idx.len()];
    let hessian = time(&mut || energy.hessian_values(&z, &mut values));
    let symbolic = time(&mut || {
        SparseCholesky::new(pattern.dim, &pattern.col_ptr, &pattern.row_idx).expect("pattern");
    });
    let mut cholesky =
        SparseCholesky::new(pattern.dim, &pattern.col_ptr, &pattern.row_idx).expect("pattern");
    let mut factorised = true;
    let numeric = time(&mut || factorised &= cholesky.factorise(&values).is_ok());
    let mut rhs = grad.clone();
    let solve = time(&mut || {
        rhs.copy_from_slice(&grad);
        cholesky.solve_in_place(&mut rhs);
    });
    let outputs = time(&mut || {
        problem.answer(&guess, 0.0);
        codend::scene::nodal_residual(&problem.net, &problem.law, &guess, &problem.loads);
    });
    let guess_rest = unsolved - net_build - energy_build - sector - outputs;
    let cold_bound = unsolved + symbolic + gradient;
    let newton_step = hessian + numeric + solve + gradient;
    let warm_bound = solve + 2.0 * gradient;
    let ms = |v: f64| format!("{:.2}", v * 1e3);
    writeln!(
        md,
        "## Where the time goes (paper-circle, medians of {repeats})\n\n\
         | piece | ms |\n|---|---|\n\
         | `Scene::unsolved`: net, energy, sector guess, outputs of the guess | {} |\n\
         | of which building the net (`Codend::new`) | {} |\n\
         | of which the energy and its Hessian pattern (`TotalEnergy::new`) | {} |\n\
         | of which the sector solve (~{} unknowns, Newton to 1e-9 N) | {} |\n\
         | of which the outputs of the guess (as the row below) | {} |\n\
         | of which the rest: mapping the sector onto the net (`map_to_net`) | {} |\n\
         | one value + gradient evaluation | {} |\n\
         | one Hessian assembly | {} |\n\
         | symbolic analysis (AMD, supernodes; once per net) | {} |\n\
         | one numeric factorisation{} | {} |\n\
         | one triangular solve pair | {} |\n\
         | outputs (twine forces, nodal residual) | {} |\n\n\
         Lower bounds with this design: a cold solve costs at least the scene build, the \
         symbolic analysis (done before the first iteration even when none is needed) and one \
         gradient: **{} ms** as the code stands, **{} ms** without the mapping; each Newton \
         step adds a Hessian, a factorisation, a solve and a gradient (**{} ms**). A warm step \
         needs at least one solve with a kept factorisation and two gradients (the step and the \
         check): **{} ms**; without a factorisation to reuse, one step more.\n",
        ms(unsolved),
        ms(net_build),
        ms(energy_build),
        2 * (2 * PAPER_MESHES_ALONG - 1) + 1,
        ms(sector),
        ms(outputs),
        ms(guess_rest),
        ms(gradient),
        ms(hessian),
        ms(symbolic),
        if factorised {
            ""
        } else {
            " (**failed: not positive definite at the guess**)"
        },
        ms(numeric),
        ms(solve),
        ms(outputs),
        ms(cold_bound),
        ms(cold_bound - guess_rest),
        ms(newton_step),
        ms(warm_bound),
    )
    .unwrap();
}

// ---------------------------------------------------------------------------------------
// FMU-level timings, through the exported FMI functions in-process.

struct Fmu(fmi2Component);

fn value_reference(name: &str) -> fmi2ValueReference {
    by_name(name)
        .unwrap_or_else(|| panic!("{name} is not an FMU variable"))
        .value_reference
}

impl Fmu {
    fn new() -> Fmu {
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = CString::new(GUID).expect("GUID");
        // SAFETY: valid C strings and callback table; the FMU copies the table.
        let c = unsafe {
            fmi2Instantiate(
                c"bench".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        Fmu(c)
    }

    /// Setup and initialisation; returns the time of fmi2ExitInitializationMode, s.
    fn init(&self) -> f64 {
        // SAFETY: a live instance from fmi2Instantiate.
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.0, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.0), fmi2Status::fmi2OK);
            let t = Instant::now();
            let status = fmi2ExitInitializationMode(self.0);
            let seconds = t.elapsed().as_secs_f64();
            assert_eq!(status, fmi2Status::fmi2OK, "fmi2ExitInitializationMode");
            seconds
        }
    }

    fn set(&self, name: &str, value: f64) {
        let vr = value_reference(name);
        // SAFETY: one value reference, one value.
        let status = unsafe { fmi2SetReal(self.0, &vr, 1, &value) };
        assert_eq!(status, fmi2Status::fmi2OK, "set {name}");
    }

    fn integer(&self, name: &str) -> i32 {
        let vr = value_reference(name);
        let mut v = -1;
        // SAFETY: one value reference, one slot.
        let status = unsafe { fmi2GetInteger(self.0, &vr, 1, &mut v) };
        assert_eq!(status, fmi2Status::fmi2OK, "get {name}");
        v
    }

    /// One step; returns its time, s.
    fn step(&self, t: f64) -> f64 {
        let start = Instant::now();
        // SAFETY: a live, initialised instance.
        let status = unsafe { fmi2DoStep(self.0, t, 0.1, fmi2True) };
        let seconds = start.elapsed().as_secs_f64();
        assert_eq!(status, fmi2Status::fmi2OK, "fmi2DoStep at t = {t}");
        seconds
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once.
        unsafe { fmi2FreeInstance(self.0) }
    }
}

/// One FMU instance: initialise, warm steps alternating the flow by 5 %, unchanged steps.
fn fmu_life(warm_steps: usize, unchanged_steps: usize) -> (f64, Vec<f64>, Vec<f64>, i32) {
    let fmu = Fmu::new();
    let cold = fmu.init();
    let mut t = 0.0;
    let mut warm = Vec::new();
    for i in 0..warm_steps {
        fmu.set("flow.x", if i % 2 == 0 { FLOW_CHANGE } else { 1.0 });
        warm.push(fmu.step(t));
        t += 0.1;
    }
    let iterations = fmu.integer("solver.iterations");
    let mut unchanged = Vec::new();
    for _ in 0..unchanged_steps {
        unchanged.push(fmu.step(t));
        t += 0.1;
    }
    (cold, warm, unchanged, iterations)
}

/// In a child process (`CODEND_BENCH_MEMORY_CHILD`): one FMU instance's life, then the peak
/// resident set; `baseline`: the same process without an instance.
fn memory_child(kind: &str) -> ! {
    if kind != "baseline" {
        let _ = fmu_life(4, 10);
    }
    println!("VmHWM {}", proc_status_kb("VmHWM").unwrap_or(0));
    std::process::exit(0);
}

fn child_peak_kb(kind: &str) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let out = std::process::Command::new(exe)
        .env("CODEND_BENCH_MEMORY_CHILD", kind)
        .output()
        .ok()?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM ")?.trim().parse().ok())
}

fn fmu_section(md: &mut String, mode: &Mode) {
    let mut cold = Vec::new();
    let mut first = Vec::new();
    let mut warm = Vec::new();
    let mut unchanged = Vec::new();
    let mut iterations = 0;
    for _ in 0..mode.fmu_instances {
        let (c, w, u, it) = fmu_life(mode.warm_steps, mode.unchanged_steps);
        cold.push(c);
        first.push(w[0]);
        warm.extend_from_slice(&w[1..]);
        unchanged.extend(u);
        iterations = it;
    }
    // The same through the scene API.
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let mut scene_cold = Vec::new();
    let mut scene_first = Vec::new();
    let mut scene_warm = Vec::new();
    let mut scene_unchanged = Vec::new();
    let mut reports = (None, None, None);
    for _ in 0..mode.fmu_instances {
        let t = Instant::now();
        let mut scene = Scene::new(&config, None).expect("paper circle solves");
        scene_cold.push(t.elapsed().as_secs_f64());
        reports.0 = Some(scene.last_report());
        let base = scene.inputs();
        for i in 0..mode.warm_steps {
            let speed = if i % 2 == 0 { FLOW_CHANGE } else { 1.0 };
            let t = Instant::now();
            let report = scene
                .update(Inputs {
                    flow: Vector3::new(speed, 0.0, 0.0),
                    ..base
                })
                .expect("warm step");
            let seconds = t.elapsed().as_secs_f64();
            if i == 0 {
                scene_first.push(seconds);
                reports.1 = Some(report);
            } else {
                scene_warm.push(seconds);
                reports.2 = Some(report);
            }
        }
        let inputs = scene.inputs();
        for _ in 0..mode.unchanged_steps {
            let t = Instant::now();
            scene.update(inputs).expect("unchanged");
            scene_unchanged.push(t.elapsed().as_secs_f64());
        }
    }
    let baseline = child_peak_kb("baseline");
    let peak = child_peak_kb("instance");
    let memory = match (peak, baseline) {
        (Some(p), Some(b)) => format!(
            "{:.1} MB peak resident set of a process holding one initialised instance after \
             warm steps (VmHWM; {:.1} MB of it is the process without an instance)",
            p as f64 / 1024.0,
            b as f64 / 1024.0
        ),
        _ => "not measured (no /proc/self/status)".into(),
    };
    let counts = |r: Option<SolveReport>| {
        r.map_or("-".into(), |r| {
            format!("{} it, {} fact.", r.iterations, r.factorisations)
        })
    };
    let target = |value: f64, limit: f64| if value < limit { "met" } else { "**missed**" };
    let min = |v: &[f64]| duration(v.iter().copied().fold(f64::INFINITY, f64::min));
    let (c, f, w, u) = (
        median(cold.clone()),
        median(first.clone()),
        median(warm.clone()),
        median(unchanged.clone()),
    );
    let peak_mb = peak.map_or(f64::NAN, |p| p as f64 / 1024.0);
    writeln!(
        md,
        "## FMU-level timings (paper-circle, 10,401 nodes, default tolerance 1e-6 N)\n\n\
         Through the exported FMI functions called in-process (as a master calls the shared \
         library; no logger), {} instances: cold = `fmi2ExitInitializationMode` (builds the \
         net, the sector guess and the first equilibrium); warm = `fmi2DoStep` after `flow.x` \
         changed by 5 % (alternating 1.05 and 1 m/s, {} steps per instance; the last reported \
         {iterations} solver iterations), the first step after initialisation apart (it has a \
         factorisation to reuse only if the initial solve needed a Newton step); unchanged = \
         `fmi2DoStep` with the same inputs ({} steps per instance). Medians; the scene API alone \
         (`Scene::new`, `Scene::update`) beside it, with its solver counts.\n\n\
         | | FMU median | FMU min | Scene API median | Scene API solver | target (issue 4) | |\n\
         |---|---|---|---|---|---|---|\n\
         | cold solve | {} | {} | {} | {} | < 0.1 s | {} |\n\
         | first warm step, flow +5 % | {} | {} | {} | {} | < 5 ms | {} |\n\
         | later warm steps, flow ±5 % | {} | {} | {} | {} | < 5 ms | {} |\n\
         | unchanged step | {} | {} | {} | 0 it | < 10 µs | {} |\n\
         | peak memory | {peak_mb:.1} MB | | | | < 100 MB | {} |\n\n\
         Memory: {memory}.\n",
        mode.fmu_instances,
        mode.warm_steps,
        mode.unchanged_steps,
        duration(c),
        min(&cold),
        duration(median(scene_cold)),
        counts(reports.0),
        target(c, 0.1),
        duration(f),
        min(&first),
        duration(median(scene_first)),
        counts(reports.1),
        target(f, 5e-3),
        duration(w),
        min(&warm),
        duration(median(scene_warm)),
        counts(reports.2),
        target(w, 5e-3),
        duration(u),
        min(&unchanged),
        duration(median(scene_unchanged)),
        target(u, 10e-6),
        target(peak_mb, 100.0),
    )
    .unwrap();
}

fn main() {
    if let Ok(kind) = std::env::var("CODEND_BENCH_MEMORY_CHILD") {
        memory_child(&kind);
    }
    let mode = Mode::from_env();
    let started = Instant::now();
    let mut md = String::new();
    let mut body = String::new();
    let mut headline = Vec::new();

    fmu_section(&mut body, &mode);
    profile_section(&mut body, &mode);
    let mut scenes = String::new();
    for name in &mode.scenes {
        scene_section(&mut scenes, &mut headline, name, &mode);
    }
    resolution_section(&mut body, &mode);
    scaling_section(&mut body, &mode);

    writeln!(
        md,
        "## Work-precision: run time against error\n\n\
         Command: `{}cargo bench --bench work_precision` ({} mode{}). Times are wall-clock \
         seconds on one thread from the start of the work a user would wait for; errors are \
         against a reference equilibrium at 1e-11 N. Each method runs once to 1e-10 N and the \
         iterate at which its residual first reaches each tolerance is the answer a solve with \
         that tolerance returns (the iterates do not depend on the tolerance), so one run gives \
         the whole curve; the bookkeeping time (copying that iterate, computing its outputs) is \
         subtracted. Before each warm run the solver state of a solved scene (workspace and \
         lagged factorisation) is re-created, and the start is guessed exactly as \
         `Scene::update` does (checked below against `Scene::update` itself).\n",
        if mode.quick {
            "CODEND_BENCH_QUICK=1 "
        } else {
            ""
        },
        if mode.quick { "quick" } else { "full" },
        if mode.quick {
            ": circle only, small caps, few repeats — the numbers are indicative"
        } else {
            ""
        },
    )
    .unwrap();
    writeln!(
        md,
        "### Time to the default tolerance (1e-6 N)\n\n\
         | scene | start | method | time s | iterations | cod-end error m | × Newton |\n\
         |---|---|---|---|---|---|---|\n{}\n",
        headline.join("\n")
    )
    .unwrap();
    md.push_str(&scenes);
    md.push_str(&body);
    writeln!(
        md,
        "\nWhole work-precision run: {:.1} s; peak memory of the benchmark process {:.0} MB.\n",
        started.elapsed().as_secs_f64(),
        proc_status_kb("VmHWM").unwrap_or(0) as f64 / 1024.0
    )
    .unwrap();
    print!("{md}");
    std::fs::write(common::markdown_dir().join("work-precision.md"), &md).expect("write markdown");
}
