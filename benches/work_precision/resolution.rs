//! The resolution study: the same physical net (the paper net's circumference and length of
//! netting, loads and law scaled with the mesh side) at coarser and finer meshes, each solved
//! cold with the default Newton and compared with the finest net's reference; its table and
//! plot. `scaled_config` is also the net family of the scaling section.

use crate::common;
use crate::common::plot::{self, Panel, Series, PALETTE};
use crate::problem::{Answer, Problem};
use crate::runs::{cold_run, guess_of, median_run, solve_reference, Method, Start};
use crate::tables::{sci, MARKERS};
use crate::tracker::Run;
use crate::{
    Mode, DEFAULT_LEVEL, ERROR_FLOOR, PAPER_MESHES_ALONG, PAPER_MESHES_AROUND, PAPER_MESH_SIDE,
};
use codend::model::{LoadModel, TwineLaw};
use codend::net::CodendSpec;
use codend::scene::{NetSource, SceneConfig};
use std::fmt::Write as _;

/// The same physical net at `n × m` meshes: N·l0 and M·l0 as on the paper net, loads per knot
/// ∝ l0² (netting area per knot), twine law ∝ l0 (tension per unit width of netting, hence the
/// stretch, independent of the mesh).
pub fn scaled_config(n: usize, m: usize) -> SceneConfig {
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

pub fn resolution_section(md: &mut String, mode: &Mode) {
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
