//! Newton against the paper's Polak–Ribière CG on `paper-circle`, in one run: time and
//! iterations to reach each residual level, from the paper's start (the cone) and from
//! codend's start (the mapped axisymmetric sector equilibrium), and their ratio.
//!
//! `cargo bench --bench newton_vs_cg` (env `CODEND_BENCH_CG_ITERATIONS`, default 20000, caps
//! the CG; `CODEND_BENCH_REPEATS`, default 5, repeats of each Newton run; the median is shown).
//! Prints a Markdown section and writes it to `target/bench/newton-vs-cg.md`.

use codend::model::{SlackStiffness, TotalEnergy};
use codend::net::CONE_STRETCH;
use codend::scene::{EnergyObjective, Scene, SceneConfig};
use codend::solver::{
    ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective,
};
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
    record(&mut reached, objective.residual(&g), t0.elapsed().as_secs_f64(), 0);
    let mut newton = Newton::new(&objective).expect("pattern");
    let params = NewtonParams {
        tolerance,
        ..Default::default()
    };
    newton.minimise(&mut objective, &mut z, &params, |p| {
        record(&mut reached, p.residual, t0.elapsed().as_secs_f64(), p.iteration)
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
    record(&mut reached, objective.residual(&g), t0.elapsed().as_secs_f64(), 0);
    let params = ConjugateGradientParams {
        tolerance: 1e-6,
        max_iterations: cap,
        ..Default::default()
    };
    let report = ConjugateGradient::new(objective.dim()).minimise(&mut objective, &mut z, &params, |p| {
        record(&mut reached, p.residual, t0.elapsed().as_secs_f64(), p.iteration)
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

fn main() {
    let cap = env_usize("CODEND_BENCH_CG_ITERATIONS", 20_000);
    let repeats = env_usize("CODEND_BENCH_REPEATS", 5).max(1);
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let scene = Scene::unsolved(&config, None).expect("paper net");
    let codend = scene.codend().expect("generated cod-end");
    let node = codend.codend_node;
    let starts = [
        ("paper's cone", codend.cone(CONE_STRETCH)),
        ("codend's sector guess", scene.positions().to_vec()),
    ];
    let mut md = String::new();
    writeln!(
        md,
        "## Newton vs the paper's PR-CG on paper-circle (10,401 nodes, 30,903 unknowns)\n\n\
         Command: `cargo bench --bench newton_vs_cg` (CG capped at {cap} iterations; Newton \
         times are medians of {repeats} runs, CG is one run; both include their setup: \
         Newton's symbolic factorisation, CG's workspace).\n"
    )
    .unwrap();
    for (name, start) in &starts {
        let s = setup(start, &scene);
        let mut newton_runs = Vec::new();
        let mut z_ref = Vec::new();
        for _ in 0..repeats {
            let (reached, _, z) = run_newton(&s, 1e-10);
            newton_runs.push(reached);
            z_ref = z;
        }
        let x_ref = codend_x(&s, &z_ref, node);
        let (cg, cg_total, z_cg, cg_residual) = run_cg(&s, cap);
        let x_cg = codend_x(&s, &z_cg, node);
        writeln!(md, "### From {name}\n").unwrap();
        writeln!(
            md,
            "| residual ≤ N | Newton s | Newton iters | PR-CG s | PR-CG iters | CG / Newton time |\n|---|---|---|---|---|---|"
        )
        .unwrap();
        for (k, level) in LEVELS.iter().enumerate() {
            let times: Vec<f64> = newton_runs.iter().filter_map(|r| r[k].map(|v| v.0)).collect();
            let newton = (times.len() == repeats).then(|| {
                (median(times), newton_runs[0][k].expect("reached").1)
            });
            let fmt_opt = |v: Option<(f64, usize)>| match v {
                Some((t, i)) => (format!("{t:.4}"), i.to_string()),
                None => ("not reached".into(), "-".into()),
            };
            let (nt, ni) = fmt_opt(newton);
            let (ct, ci) = fmt_opt(cg[k]);
            let ratio = match (newton, cg[k]) {
                (Some((a, _)), Some((b, _))) if a > 0.0 => format!("{:.0}×", b / a),
                _ => "-".into(),
            };
            writeln!(md, "| {level:.0e} | {nt} | {ni} | {ct} | {ci} | {ratio} |").unwrap();
        }
        writeln!(
            md,
            "\nPR-CG after {cap} iterations ({cg_total:.1} s): residual {cg_residual:.2e} N, \
             cod-end x off the Newton equilibrium (1e-10 N) by {:.2e} m.\n",
            (x_cg - x_ref).abs()
        )
        .unwrap();
    }
    print!("{md}");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("target/bench");
    std::fs::write(dir.join("newton-vs-cg.md"), &md).expect("write");
}
