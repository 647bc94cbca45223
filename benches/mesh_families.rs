//! The mesh families (issue 14): cold-solve and warm-step time of T90 and square nets against
//! the diamond net of the same node count, and what the mesh-opening stiffness costs
//! (iterations and time). The issue asks each family to stay within 2× of the diamond.
//!
//! Nets of the same node count: diamond N × M (2MN + 1 knots), T90 N × M/2 (4(M/2)N + 1),
//! square N × 2M (2MN + 1). Each opening is a circle or an ellipse at the same fraction of the
//! family's own reach; paper loads along +x.
//!
//! `cargo bench --bench mesh_families` (CODEND_BENCH_QUICK=1: a 50×26 net, one repeat);
//! writes target/bench/mesh-families.md for BENCHMARKS.md.

mod common;

use codend::net::{CodendSpec, MeshType, Opening};
use codend::scene::{ColdStart, Inputs, NetSource, Scene, SceneConfig};
use nalgebra::Vector3;
use std::fmt::Write;
use std::time::Instant;

/// Fraction of the family's reach the opening's larger semi-axis is.
const REACH: f64 = 0.6;

struct Row {
    family: String,
    nodes: usize,
    case: &'static str,
    seconds: f64,
    iterations: usize,
    factorisations: usize,
    residual: f64,
}

/// The family's net of about the node count of the diamond N × M.
fn spec_of(mesh: MeshType, n: usize, m: usize, l0: f64) -> CodendSpec {
    let meshes_along = match mesh {
        MeshType::Diamond => m,
        MeshType::T90 { .. } => m / 2,
        MeshType::Square => 2 * m,
    };
    CodendSpec {
        meshes_around: n,
        meshes_along,
        mesh_side: l0,
    }
}

fn config(mesh: MeshType, spec: CodendSpec, ellipse: bool, k_b: f64) -> SceneConfig {
    let r = REACH * mesh.max_opening_radius(&spec);
    let mut c = SceneConfig {
        net: NetSource::Codend(spec),
        mesh,
        opening: Opening::Ellipse {
            a: r,
            b: if ellipse { 0.6 * r } else { r },
        },
        opening_stiffness: k_b,
        ..Default::default()
    };
    c.solver.max_iterations = 500;
    c
}

/// The warm cases: a change of inputs from the scene's own.
fn warm(case: &str, base: Inputs) -> Inputs {
    match case {
        "warm +5 % flow" => Inputs {
            flow: base.flow * 1.05,
            ..base
        },
        "warm −2 % opening" => Inputs {
            opening_a: base.opening_a * 0.98,
            opening_b: base.opening_b * 0.98,
            ..base
        },
        "warm 1° yaw" => {
            let u = base.flow.norm();
            let t = 1f64.to_radians();
            Inputs {
                flow: Vector3::new(u * t.cos(), u * t.sin(), 0.0),
                ..base
            }
        }
        other => unreachable!("no case {other}"),
    }
}

const CASES: [&str; 6] = [
    "cold circle",
    "cold ellipse",
    "cold ellipse, direct",
    "warm +5 % flow",
    "warm −2 % opening",
    "warm 1° yaw",
];

/// Median time over `repeats` of one case, with the last run's counts.
fn run(c: &SceneConfig, case: &'static str, repeats: usize, family: String) -> Row {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats {
        let (seconds, report, residual, nodes) = if let Some(case) = case.strip_prefix("cold") {
            let mut c = c.clone();
            if case.contains("ellipse") {
                let (a, _) = c.opening.size();
                c.opening = c.opening.with_size(a, 0.6 * a);
            }
            // The baseline of the cold route through the circle (`solver.cold_start`): the
            // solve from the guess on the ellipse.
            if case.contains("direct") {
                c.solver.cold_start = ColdStart::Direct;
            }
            let t = Instant::now();
            let scene = Scene::new(&c, None).unwrap_or_else(|e| panic!("{family} {case}: {e}"));
            let seconds = t.elapsed().as_secs_f64();
            let nodes = scene.net().nodes.len();
            (
                seconds,
                scene.last_report(),
                scene.outputs().residual,
                nodes,
            )
        } else {
            let mut scene = Scene::new(c, None).unwrap_or_else(|e| panic!("{family}: {e}"));
            let target = warm(case, scene.inputs());
            let t = Instant::now();
            let report = scene
                .update(target)
                .unwrap_or_else(|e| panic!("{family} {case}: {e}"));
            let seconds = t.elapsed().as_secs_f64();
            let nodes = scene.net().nodes.len();
            (seconds, report, scene.outputs().residual, nodes)
        };
        times.push(seconds);
        last = Some((report, residual, nodes));
    }
    let (report, residual, nodes) = last.expect("one repeat at least");
    eprintln!(
        "{family} {case}: {} ({} it)",
        common::duration(common::median(times.clone())),
        report.iterations
    );
    Row {
        family,
        nodes,
        case,
        seconds: common::median(times),
        iterations: report.iterations,
        factorisations: report.factorisations,
        residual,
    }
}

fn main() {
    let quick = common::quick();
    let repeats = common::env_usize("CODEND_BENCH_REPEATS", if quick { 1 } else { 3 });
    let (n, m, l0) = if quick {
        (50, 26, 0.1)
    } else {
        (100, 52, 0.05)
    };
    let t90 = MeshType::T90 {
        knot_side: l0 / 5.0,
    };
    let families = [MeshType::Diamond, t90, MeshType::Square];
    let mut rows = Vec::new();
    for mesh in families {
        let spec = spec_of(mesh, n, m, l0);
        let c = config(mesh, spec, false, 0.0);
        for case in CASES {
            rows.push(run(&c, case, repeats, mesh.name().to_string()));
        }
    }
    // The mesh-opening stiffness: each family, two stiffnesses, cold ellipse and a warm step.
    let mut bent = Vec::new();
    for mesh in families {
        let spec = spec_of(mesh, n, m, l0);
        for k_b in [1e-5, 1e-4] {
            let c = config(mesh, spec, false, k_b);
            for case in [
                "cold circle",
                "cold ellipse",
                "cold ellipse, direct",
                "warm +5 % flow",
            ] {
                let family = format!("{} k_b = {k_b:.0e}", mesh.name());
                bent.push(run(&c, case, repeats, family));
            }
        }
    }
    let mut md = String::new();
    writeln!(
        md,
        "## Mesh families: T90 and square against the diamond net of the same node count\n\n\
         `cargo bench --bench mesh_families`{}. Diamond {n} × {m} meshes, T90 {n} × {} (knot \
         side l0/5), square {n} × {}, l0 = {l0} m; circle (or ellipse b = 0.6 a) at {REACH} of \
         each family's reach; paper loads at 1 m/s; tolerance 1e-6 N; median of {repeats}. \
         Ratio: the family's time over the diamond's in the same case (the issue asks ≤ 2). \
         `cold ellipse` is the default cold solve (for T90 and square without knot bending through \
         the circle of radius √(ab) first), `cold ellipse, direct` its baseline in the same \
         run: the solve from the guess on the ellipse (`solver.cold_start = direct`).\n",
        if quick { " (quick mode)" } else { "" },
        m / 2,
        2 * m
    )
    .unwrap();
    md.push_str("| family | nodes | case | time | × diamond | Newton iterations | factorisations | residual N |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for r in &rows {
        let diamond = rows
            .iter()
            .find(|d| d.family == "diamond" && d.case == r.case)
            .map_or(f64::NAN, |d| d.seconds);
        writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {:.1e} |",
            r.family,
            r.nodes,
            r.case,
            common::duration(r.seconds),
            r.seconds / diamond,
            r.iterations,
            r.factorisations,
            r.residual
        )
        .unwrap();
    }
    md.push_str(
        "\n### The mesh-opening stiffness: iterations and time\n\n\
         The same nets with `law.opening_stiffness` k_b (N·m/rad); × k_b = 0: the time over the \
         same family's and case's without stiffness (above).\n\n",
    );
    md.push_str(
        "| family | case | time | × k_b = 0 | Newton iterations | factorisations | residual N |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|\n");
    for r in &bent {
        let name = r.family.split(' ').next().unwrap_or_default();
        let free = rows
            .iter()
            .find(|d| d.family == name && d.case == r.case)
            .map_or(f64::NAN, |d| d.seconds);
        writeln!(
            md,
            "| {} | {} | {} | {:.2} | {} | {} | {:.1e} |",
            r.family,
            r.case,
            common::duration(r.seconds),
            r.seconds / free,
            r.iterations,
            r.factorisations,
            r.residual
        )
        .unwrap();
    }
    let path = common::markdown_dir().join("mesh-families.md");
    std::fs::write(&path, md).expect("write target/bench/mesh-families.md");
    eprintln!("wrote {}", path.display());
}
