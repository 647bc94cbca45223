//! Directional derivatives after a step (issue 11's target: the full 3×3 d drag / d flow and
//! the 3×2 d codend / d opening in ≤ 10 ms on the paper net): each run restores the cold
//! equilibrium, takes one warm step (+5 % flow, or a 2 % narrower opening), then asks
//! `Scene::output_change` for the five directions (flow.x, flow.y, flow.z, opening.a,
//! opening.b) — what `fmi2GetDirectionalDerivative` calls, one known input per call. The first
//! call after a step pays the factorisation of the new equilibrium and one lockstep Krylov
//! solve for the tangents of its group of inputs (flow, opening, catch; each pass of
//! triangular solves serving every column; on a mirror-folded scene flow.z is a group of its
//! own, on the reversed half), and
//! keeps the columns of `d outputs / d inputs`; the others are products with them. Also: the
//! door-spread loop's two calls (opening.a, opening.b), and a towing loop of steps with and
//! without the five calls.
//!
//! `cargo bench --bench derivatives` (CODEND_BENCH_QUICK=1: the 50×26 net only, 3 runs).
//! Writes target/bench/derivatives.md for BENCHMARKS.md.

mod common;

use codend::model::LoadModel;
use codend::net::{CodendSpec, Opening};
use codend::scene::{Inputs, NetSource, Scene, SceneConfig, Sensitivities};
use std::fmt::Write;
use std::time::Instant;

struct Case {
    label: &'static str,
    net: CodendSpec,
    loads: LoadModel,
    step: fn(Inputs) -> Inputs,
    step_label: &'static str,
}

fn faster(mut p: Inputs) -> Inputs {
    p.flow *= 1.05;
    p
}

fn narrower(mut p: Inputs) -> Inputs {
    p.opening_a *= 0.98;
    p
}

/// Medians over the runs, s.
struct Timing {
    step: f64,
    first: f64,
    /// The flow.z call (the reversed half's own group on a mirror-folded scene).
    flow_z: f64,
    /// The opening.a call (the opening's group: a and b).
    opening_a: f64,
    all_five: f64,
    /// The two calls d / d opening.a and d / d opening.b after a step.
    opening_only: f64,
    /// Per step of [`LOOP_STEPS`] towing steps, stepping alone and stepping with the five
    /// derivative calls after each step.
    loop_step: f64,
    loop_step_and_five: f64,
}

/// Steps of the loop measurement: each turns the flow 0.2° in the horizontal plane, speeds it
/// up 0.5 % and narrows the opening 0.1 % (issue 10's towing class: every input changing).
const LOOP_STEPS: usize = 10;

fn towing_step(p: Inputs) -> Inputs {
    let turn = 0.2_f64.to_radians();
    let (c, s) = (turn.cos(), turn.sin());
    let mut q = p;
    q.flow.x = 1.005 * (c * p.flow.x - s * p.flow.y);
    q.flow.y = 1.005 * (s * p.flow.x + c * p.flow.y);
    q.opening_a *= 0.999;
    q
}

/// Median wall time per step of `LOOP_STEPS` steps from `cold`, with the five derivative
/// calls after each step when `derivatives` (the step and the calls timed together).
fn loop_time(scene: &mut Scene, cold: &codend::scene::SceneState, derivatives: bool) -> f64 {
    scene.restore(cold).expect("restore");
    let mut times = Vec::with_capacity(LOOP_STEPS);
    for _ in 0..LOOP_STEPS {
        let target = towing_step(scene.inputs());
        let t = Instant::now();
        scene.update(target).expect("towing step");
        if derivatives {
            for j in 0..5 {
                let change = scene
                    .output_change(&Sensitivities::unit(j))
                    .expect("derivative");
                std::hint::black_box(change);
            }
        }
        times.push(t.elapsed().as_secs_f64());
    }
    common::median(times)
}

fn measure(case: &Case, runs: usize) -> Timing {
    let config = SceneConfig {
        net: NetSource::Codend(case.net),
        opening: Opening::Ellipse { a: 0.8, b: 0.8 },
        loads: case.loads,
        ..Default::default()
    };
    let mut scene = Scene::new(&config, None).expect("cold equilibrium");
    let cold = scene.state().clone();
    let target = (case.step)(scene.inputs());
    let (mut step, mut first, mut further, mut all) = (vec![], vec![], vec![], vec![]);
    let (mut opening, mut across) = (vec![], vec![]);
    for _ in 0..runs {
        scene.restore(&cold).expect("restore");
        let t = Instant::now();
        scene.update(target).expect("warm step");
        step.push(t.elapsed().as_secs_f64());
        let mut times = [0.0; 5];
        for (j, time) in times.iter_mut().enumerate() {
            let t = Instant::now();
            let change = scene
                .output_change(&Sensitivities::unit(j))
                .expect("derivative");
            *time = t.elapsed().as_secs_f64();
            std::hint::black_box(change);
        }
        first.push(times[0]);
        across.push(times[2]);
        further.push(times[3]);
        all.push(times.iter().sum());
        // The door-spread loop's calls: d / d opening.a and d / d opening.b only.
        scene.restore(&cold).expect("restore");
        scene.update(target).expect("warm step");
        let t = Instant::now();
        for j in [3, 4] {
            let change = scene
                .output_change(&Sensitivities::unit(j))
                .expect("derivative");
            std::hint::black_box(change);
        }
        opening.push(t.elapsed().as_secs_f64());
    }
    let (mut alone, mut with) = (vec![], vec![]);
    for _ in 0..runs.min(3) {
        alone.push(loop_time(&mut scene, &cold, false));
        with.push(loop_time(&mut scene, &cold, true));
    }
    Timing {
        loop_step: common::median(alone),
        loop_step_and_five: common::median(with),
        step: common::median(step),
        first: common::median(first),
        flow_z: common::median(across),
        opening_only: common::median(opening),
        opening_a: common::median(further),
        all_five: common::median(all),
    }
}

fn main() {
    let quick = common::quick();
    let small = CodendSpec {
        meshes_around: 50,
        meshes_along: 26,
        mesh_side: 0.1,
    };
    let mut nets = vec![("50×26", small)];
    if !quick {
        nets.push(("paper 100×52", CodendSpec::paper()));
    }
    let runs = if quick { 3 } else { 5 };
    let mut md = String::new();
    let _ = writeln!(md, "## Directional derivatives after a step\n");
    let _ = writeln!(
        md,
        "Command: `cargo bench --bench derivatives`{}. From the cold equilibrium of the 0.8 m \
         circle at 1 m/s, one warm step, then `Scene::output_change` (what \
         `fmi2GetDirectionalDerivative` calls) for flow.x, flow.y, flow.z, opening.a, opening.b \
         — the full 3×3 d drag / d flow and 3×2 d codend / d opening. Medians of {runs} runs. \
         The first call after a step factorises the new equilibrium and solves the tangents of \
         its group of inputs at once (one lockstep Krylov solve; flow.z on the mirror's \
         reversed half with its own factor, at its first call) \
         and keeps the columns; each further call of a solved group is a product with them \
         (~0.2 µs: opening.b after opening.a). The groups: the flow components every mirror \
         of the reduction keeps (flow.x; flow.y too on a half), the opening (a, b), the catch, \
         and the flow across each mirror's plane alone on the displacements that mirror \
         reverses (flow.z; flow.y too on the quarter an axial flow keeps). \
         `opening.a, opening.b only`: the two calls of the door-spread loop after a step. \
         Issue 11's target: all five in ≤ 10 ms on the paper net. The towing loop: {LOOP_STEPS} \
         steps from the same cold equilibrium, each turning the flow 0.2° in the horizontal \
         plane, 0.5 % faster, the opening 0.1 % narrower; median time per step stepping alone, \
         and stepping with the five calls after each step (the factorisation the derivatives \
         form at each equilibrium is the next step's preconditioner). Medians of up to 3 loops.\n",
        if quick {
            " (quick mode: 50×26 net only)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        md,
        "| net | loads | step | step time | first call (flow.x) | flow.z call | opening.a call \
         | all five | opening.a, opening.b only | towing loop: step | towing loop: step + all five |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (net_label, net) in nets {
        for (loads_label, loads) in [
            ("paper (dead)", LoadModel::paper()),
            ("Morison", LoadModel::morison()),
        ] {
            for (step, step_label) in [
                (faster as fn(Inputs) -> Inputs, "flow +5 %"),
                (narrower, "opening.a −2 %"),
            ] {
                let case = Case {
                    label: loads_label,
                    net,
                    loads,
                    step,
                    step_label,
                };
                eprintln!("== {net_label}, {}, {}", case.label, case.step_label);
                let t = measure(&case, runs);
                let row = format!(
                    "| {net_label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    case.label,
                    case.step_label,
                    common::duration(t.step),
                    common::duration(t.first),
                    common::duration(t.flow_z),
                    common::duration(t.opening_a),
                    common::duration(t.all_five),
                    common::duration(t.opening_only),
                    common::duration(t.loop_step),
                    common::duration(t.loop_step_and_five)
                );
                eprintln!("{row}");
                let _ = writeln!(md, "{row}");
            }
        }
    }
    let path = common::markdown_dir().join("derivatives.md");
    std::fs::write(&path, md).expect("write derivatives.md");
    eprintln!("wrote {}", path.display());
}
