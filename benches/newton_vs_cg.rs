//! Newton against the paper's Polak–Ribière CG on `paper-circle`, in one run: time and
//! iterations to reach each residual level, from the paper's start (the cone) and from
//! codend's start (the mapped axisymmetric sector equilibrium), and their ratio.
//!
//! `cargo bench --bench newton_vs_cg` (env `CODEND_BENCH_CG_ITERATIONS`, default 20000, caps
//! the CG; `CODEND_BENCH_REPEATS`, default 5, repeats of each Newton run; the median is shown;
//! `CODEND_BENCH_QUICK=1`: cap 300, one repeat).
//! Prints a Markdown section and writes it to `target/bench/newton-vs-cg.md`.

use codend::model::{SlackStiffness, TotalEnergy};
use codend::net::CONE_STRETCH;
use codend::scene::{EnergyObjective, Scene, SceneConfig};
use codend::solver::{ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

const LEVELS: [f64; 7] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-8];

/// First (time s, iteration) at which each level was reached.
type Reached = [Option<(f64, usize)>; LEVELS.len()];

fn record(reached: &mut Reached, residual: f64, seconds: f64, iteration: usize) {
    for (k, level) in LEVELS.iter().enumerate() {
        if residual <= *level && reached[k].is_none() {
            reached[k] = Some((seconds, iteration));
        }
    }
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

struct Setup {
    energy: TotalEnergy,
}

fn setup(start: &[Vector3<f64>], scene: &Scene) -> Setup {
    let mut energy = TotalEnergy::new(scene.net(), scene.law().clone(), SlackStiffness::default());
    energy.set_reference(start);
    let mut loads = vec![Vector3::zeros(); start.len()];
    codend::model::LoadModel::paper().nodal_loads(
        scene.net(),
        &(0..start.len())
            .map(|i| scene.codend().expect("cod-end").radial_direction(i))
            .collect::<Vec<_>>(),
        Vector3::new(1.0, 0.0, 0.0),
        &mut loads,
    );
    energy.set_loads(&loads);
    Setup { energy }
}

fn run_newton(s: &Setup, tolerance: f64) -> (Reached, f64, Vec<f64>) {
    let t0 = Instant::now();
    let mut reached: Reached = [None; LEVELS.len()];
    let mut objective = EnergyObjective(&s.energy);
    let mut z = vec![0.0; objective.dim()];
    let mut g = vec![0.0; objective.dim()];
    objective.value_gradient(&z, &mut g);
    record(
        &mut reached,
        objective.residual(&g),
        t0.elapsed().as_secs_f64(),
        0,
    );
    let mut newton = Newton::new(&objective).expect("pattern");
    let params = NewtonParams {
        tolerance,
        ..Default::default()
    };
    newton.minimise(&mut objective, &mut z, &params, |p| {
        record(
            &mut reached,
            p.residual,
            t0.elapsed().as_secs_f64(),
            p.iteration,
        )
    });
    (reached, t0.elapsed().as_secs_f64(), z)
}

fn run_cg(s: &Setup, cap: usize) -> (Reached, f64, Vec<f64>, f64) {
    let t0 = Instant::now();
    let mut reached: Reached = [None; LEVELS.len()];
    let mut objective = EnergyObjective(&s.energy);
    let mut z = vec![0.0; objective.dim()];
    let mut g = vec![0.0; objective.dim()];
    objective.value_gradient(&z, &mut g);
    record(
        &mut reached,
        objective.residual(&g),
        t0.elapsed().as_secs_f64(),
        0,
    );
    let params = ConjugateGradientParams {
        tolerance: 1e-6,
        max_iterations: cap,
        ..Default::default()
    };
    let report =
        ConjugateGradient::new(objective.dim()).minimise(&mut objective, &mut z, &params, |p| {
            record(
                &mut reached,
                p.residual,
                t0.elapsed().as_secs_f64(),
                p.iteration,
            )
        });
    (reached, t0.elapsed().as_secs_f64(), z, report.residual)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn codend_x(s: &Setup, z: &[f64], node: usize) -> f64 {
    let mut p = Vec::new();
    s.energy.positions(z, &mut p);
    p[node].x
}

fn fmt_level(v: Option<(f64, usize)>) -> (String, String) {
    match v {
        Some((t, i)) => (format!("{t:.4}"), i.to_string()),
        None => ("not reached".into(), "-".into()),
    }
}

fn ratio(a: Option<(f64, usize)>, b: Option<(f64, usize)>) -> String {
    match (a, b) {
        (Some((a, _)), Some((b, _))) if a > 0.0 => format!("{:.0}×", b / a),
        _ => "-".into(),
    }
}

/// Median over runs of the time at which each level was reached (None if any run missed it).
fn median_reached(runs: &[Reached], offsets: &[f64]) -> Reached {
    let mut out: Reached = [None; LEVELS.len()];
    for (k, slot) in out.iter_mut().enumerate() {
        let times: Option<Vec<f64>> = runs
            .iter()
            .zip(offsets)
            .map(|(r, o)| r[k].map(|v| v.0 + o))
            .collect();
        *slot = times.map(|t| (median(t), runs[0][k].expect("reached").1));
    }
    out
}

/// `CODEND_BENCH_QUICK=1`: the development run (small CG cap, one repeat).
fn quick() -> bool {
    std::env::var("CODEND_BENCH_QUICK").is_ok_and(|v| !v.is_empty() && v != "0")
}

fn main() {
    let quick = quick();
    let cap = env_usize(
        "CODEND_BENCH_CG_ITERATIONS",
        if quick { 300 } else { 20_000 },
    );
    let repeats = env_usize("CODEND_BENCH_REPEATS", if quick { 1 } else { 5 }).max(1);
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    // codend's cold start: building the scene computes the sector guess; time it per run.
    let mut guess_seconds = Vec::new();
    let mut scene = None;
    for _ in 0..repeats {
        let t = Instant::now();
        scene = Some(Scene::unsolved(&config, None).expect("paper net"));
        guess_seconds.push(t.elapsed().as_secs_f64());
    }
    let scene = scene.expect("built");
    let codend = scene.codend().expect("generated cod-end");
    let node = codend.codend_node;
    let cone = codend.cone(CONE_STRETCH);
    let guess = scene.positions().to_vec();

    let run_newtons = |s: &Setup| {
        let mut runs = Vec::new();
        let mut z = Vec::new();
        for _ in 0..repeats {
            let (reached, _, zz) = run_newton(s, 1e-10);
            runs.push(reached);
            z = zz;
        }
        (runs, z)
    };
    let from_cone = setup(&cone, &scene);
    let from_guess = setup(&guess, &scene);
    let (newton_cone, z_ref_cone) = run_newtons(&from_cone);
    let (newton_guess, _) = run_newtons(&from_guess);
    let (cg_cone, cg_cone_total, z_cg_cone, cg_cone_residual) = run_cg(&from_cone, cap);
    let (cg_guess, cg_guess_total, _, cg_guess_residual) = run_cg(&from_guess, cap);
    let x_ref = codend_x(&from_cone, &z_ref_cone, node);
    let x_cg = codend_x(&from_cone, &z_cg_cone, node);

    let zeros = vec![0.0; repeats];
    let codend_cold = median_reached(&newton_guess, &guess_seconds);
    let newton_cone = median_reached(&newton_cone, &zeros);
    let newton_guess = median_reached(&newton_guess, &zeros);

    let mut md = String::new();
    writeln!(
        md,
        "## Newton vs the paper's PR-CG on paper-circle (10,401 nodes, 30,903 unknowns)\n\n\
         Command: `{}cargo bench --bench newton_vs_cg` (CG capped at {cap} iterations, one run; \
         Newton times are medians of {repeats} runs). Times in seconds from the start of the \
         method, including its setup (Newton's symbolic factorisation; for codend's cold solve \
         also building the net and the sector guess, median {:.3} s). Residual: largest nodal \
         force, N.\n",
        if quick { "CODEND_BENCH_QUICK=1 " } else { "" },
        median(guess_seconds.clone())
    )
    .unwrap();
    writeln!(
        md,
        "### codend's cold solve (sector guess + Newton) vs the paper's method (cone + PR-CG)\n\n\
         | residual ≤ N | codend s | Newton iters | paper PR-CG s | PR-CG iters | ratio |\n|---|---|---|---|---|---|"
    )
    .unwrap();
    for (k, level) in LEVELS.iter().enumerate() {
        let (a, ai) = fmt_level(codend_cold[k]);
        let (b, bi) = fmt_level(cg_cone[k]);
        writeln!(
            md,
            "| {level:.0e} | {a} | {ai} | {b} | {bi} | {} |",
            ratio(codend_cold[k], cg_cone[k])
        )
        .unwrap();
    }
    writeln!(
        md,
        "\nPR-CG from the cone after {cap} iterations ({cg_cone_total:.1} s): residual \
         {cg_cone_residual:.2e} N, cod-end x off the Newton equilibrium (1e-10 N) by {:.2e} m.\n",
        (x_cg - x_ref).abs()
    )
    .unwrap();
    for (name, newton, cg, total, residual) in [
        (
            "the paper's cone",
            &newton_cone,
            &cg_cone,
            cg_cone_total,
            cg_cone_residual,
        ),
        (
            "codend's sector guess",
            &newton_guess,
            &cg_guess,
            cg_guess_total,
            cg_guess_residual,
        ),
    ] {
        writeln!(
            md,
            "### Same start for both: {name}\n\n\
             | residual ≤ N | Newton s | Newton iters | PR-CG s | PR-CG iters | ratio |\n|---|---|---|---|---|---|"
        )
        .unwrap();
        for (k, level) in LEVELS.iter().enumerate() {
            let (a, ai) = fmt_level(newton[k]);
            let (b, bi) = fmt_level(cg[k]);
            writeln!(
                md,
                "| {level:.0e} | {a} | {ai} | {b} | {bi} | {} |",
                ratio(newton[k], cg[k])
            )
            .unwrap();
        }
        writeln!(
            md,
            "\nPR-CG: {cap} iterations in {total:.1} s, final residual {residual:.2e} N.\n"
        )
        .unwrap();
    }
    print!("{md}");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("target/bench");
    std::fs::write(dir.join("newton-vs-cg.md"), &md).expect("write");
}
