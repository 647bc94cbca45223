//! Loads that follow the net (Morison drag, the catch): run time against error of the two
//! equilibrium methods — Newton–Krylov (the default) and the fixed point (Picard) — cold and
//! warm, with the dead-load scenes of the same nets as the baseline of what a solve costs.
//!
//! `cargo bench --bench follower_loads` (CODEND_BENCH_QUICK=1: a 50×26 net, fewer repeats);
//! writes target/bench/follower-loads.md for BENCHMARKS.md.

mod common;

use codend::net::CodendSpec;
use codend::scene::{FollowerMethod, Inputs, NetSource, Scene, SceneConfig};
use std::fmt::Write;
use std::time::Instant;

/// Tolerance of the reference equilibria, N (the attainable floor is ~1e-10 N on these nets).
const REFERENCE_TOLERANCE: f64 = 1e-9;

struct Row {
    scene: &'static str,
    method: &'static str,
    case: &'static str,
    tolerance: f64,
    seconds: f64,
    iterations: usize,
    load_updates: usize,
    residual: f64,
    codend_error: f64,
    drag_error: f64,
}

fn config(name: &str, quick: bool) -> SceneConfig {
    let mut c = SceneConfig::builtin(name).expect("built-in scene");
    if quick {
        // Half the resolution with the same N·l0 and M·l0.
        c.net = NetSource::Codend(CodendSpec {
            meshes_around: 50,
            meshes_along: 26,
            mesh_side: 0.1,
        });
    }
    c
}

fn method_name(m: FollowerMethod) -> &'static str {
    match m {
        FollowerMethod::Corrector => "frozen loads, then the corrector",
        FollowerMethod::NewtonKrylov => "Newton–Krylov",
        FollowerMethod::Picard => "fixed point",
    }
}

/// The warm cases: a change of inputs from the scene's own.
fn warm_inputs(case: &str, base: Inputs) -> Inputs {
    match case {
        "warm +5 % flow" => Inputs {
            flow: base.flow * 1.05,
            ..base
        },
        "warm +1 catch mesh" => Inputs {
            blocked_meshes: base.blocked_meshes + 1.0,
            ..base
        },
        "warm −2 % opening" => Inputs {
            opening_a: base.opening_a * 0.98,
            opening_b: base.opening_b * 0.98,
            ..base
        },
        _ => base,
    }
}

fn main() {
    let quick = common::quick();
    let repeats = common::env_usize("CODEND_BENCH_REPEATS", if quick { 1 } else { 3 });
    let scenes: &[(&str, &[&str])] = &[
        ("paper-circle", &["cold", "warm +5 % flow"]),
        ("paper-ellipse", &["cold", "warm +5 % flow"]),
        (
            "morison-circle",
            &["cold", "warm +5 % flow", "warm −2 % opening"],
        ),
        ("morison-ellipse", &["cold", "warm +5 % flow"]),
        (
            "catch-circle",
            &["cold", "warm +5 % flow", "warm +1 catch mesh"],
        ),
    ];
    let tolerances = [1e-3, 1e-6];
    let methods = [
        FollowerMethod::Corrector,
        FollowerMethod::NewtonKrylov,
        FollowerMethod::Picard,
    ];
    let mut rows = Vec::new();
    for &(name, cases) in scenes {
        let base = config(name, quick);
        let follows = base.loads.follows_the_net() || base.catch.blocked_meshes > 0.0;
        for &case in cases {
            // Reference: the target inputs solved cold and tight.
            let mut reference_config = base.clone();
            reference_config.solver.tolerance = REFERENCE_TOLERANCE;
            let mut reference = Scene::new(&reference_config, None).expect("reference");
            let target = warm_inputs(case, reference.inputs());
            reference.update(target).expect("reference target");
            let (ref_codend, ref_drag) = (
                reference.outputs().codend,
                reference.outputs().opening_force,
            );
            let ms: &[FollowerMethod] = if follows { &methods } else { &methods[..1] };
            for &method in ms {
                for &tolerance in &tolerances {
                    let mut c = base.clone();
                    c.solver.tolerance = tolerance;
                    c.solver.follower_method = method;
                    let mut times = Vec::new();
                    let mut last = None;
                    for _ in 0..repeats {
                        let (seconds, scene) = if case == "cold" {
                            let t = Instant::now();
                            let scene = Scene::new(&c, None).expect("cold solve");
                            (t.elapsed().as_secs_f64(), scene)
                        } else {
                            let mut scene = Scene::new(&c, None).expect("cold solve");
                            let t = Instant::now();
                            scene.update(target).expect("warm step");
                            (t.elapsed().as_secs_f64(), scene)
                        };
                        times.push(seconds);
                        last = Some(scene);
                    }
                    let scene = last.expect("at least one repeat");
                    let r = scene.last_report();
                    let o = scene.outputs();
                    rows.push(Row {
                        scene: name,
                        method: if follows {
                            method_name(method)
                        } else {
                            "Newton (dead loads)"
                        },
                        case,
                        tolerance,
                        seconds: common::median(times),
                        iterations: r.iterations,
                        load_updates: r.load_updates,
                        residual: o.residual,
                        codend_error: (o.codend - ref_codend).norm(),
                        drag_error: (o.opening_force - ref_drag).norm(),
                    });
                    eprintln!(
                        "{name} {case} {} tol {tolerance:e}: {:.3} s",
                        rows.last().unwrap().method,
                        rows.last().unwrap().seconds
                    );
                }
            }
        }
    }
    let mut md = String::new();
    let net = if quick {
        "50×26 (quick mode)"
    } else {
        "100×52 (the paper's)"
    };
    let _ = writeln!(
        md,
        "## Loads that follow the net: Morison drag and the catch\n"
    );
    let _ = writeln!(
        md,
        "`cargo bench --bench follower_loads`; net {net}; median of {repeats} run(s). Errors \
         against the same inputs solved cold to {REFERENCE_TOLERANCE:e} N. Newton iterations \
         count the energy-Newton steps of the fixed-point updates and the Newton–Krylov steps; \
         load updates count every evaluation of the loads on a new shape. The dead-load rows \
         (paper-*) are the cost of the same nets without loads that follow.\n"
    );
    let _ = writeln!(
        md,
        "| scene | case | method | tolerance N | time s | iterations | load updates | residual N | cod-end error m | drag error N |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.0e} | {:.3} | {} | {} | {:.1e} | {:.1e} | {:.1e} |",
            r.scene,
            r.case,
            r.method,
            r.tolerance,
            r.seconds,
            r.iterations,
            r.load_updates,
            r.residual,
            r.codend_error,
            r.drag_error
        );
    }
    let path = common::markdown_dir().join("follower-loads.md");
    std::fs::write(&path, md).expect("write the Markdown section");
    eprintln!("wrote {}", path.display());
}
