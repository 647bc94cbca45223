//! Numerical stress suite, library half (issue 5): flow speeds from 0 to 5 m/s, flow directions
//! from axial through 45° and 90° yaw to reversed, openings from 0.05 m to beyond the net's
//! reach, flat ellipses, rectangles, four attached knots, twine laws from k1 = 10 N to 1e7 N
//! (linear and cubic), nets from 3×2 to 400×200 meshes, abrupt input changes, and 10,000-step
//! runs with slowly varying inputs.
//!
//! Every case ends converged (finite outputs, residual within the tolerance, every solve within
//! its iteration cap, force balance, the paper's total load) or with a clean `SceneError` whose
//! message says what happened; then the scene's state is the one saved before the step, bit for
//! bit, restoring that state gives it back, and a following reasonable step converges
//! (`support::attempt`). Cases marked `Converges` are ones the solver is measured to reach and
//! that are physically benign: an error there fails the test. `Either` marks the known weak
//! spots (measured 2026-12-24, the one left: the opening exactly at the net's reach, where the
//! check compares equal numbers), `Refused` what the contract says must be refused.
//!
//! The budgets (`stress/budgets.rs`): the memory limit holds at any limit (refused with the
//! memory message or solved within it, judged by a counting allocator), long and thin nets
//! (3 × 20,000 and 4 × 50,000 meshes), a net beyond the limit refused before it is built, the
//! time budget ending a step cleanly. The whole suite runs under an address-space cap
//! (`address_space/mod.rs`), so an allocation the library failed to refuse aborts this process
//! instead of taking the machine's memory.
//!
//! Quick mode (default, what CI runs; ~50 s on 2 cores): small nets (20×10 meshes of 0.25 m:
//! the paper net's reach with 401 nodes) plus a 3×2 net, a 200×100 and a 400×200 net, and a
//! 10,000-step run on a 12×6 net. `CODEND_STRESS=long` (~8 min): the sweeps on the paper's
//! 100×52 net as well, more laws and directions, a 4° yaw ramp to reversed flow, an ellipse on
//! 400×200, and 10,000-step runs on 20×10 and on the paper net. `-- --nocapture` prints each
//! case's time. Helpers: `stress/support.rs`; the checks of the sweeps: `stress/checks.rs`; the
//! long run: `stress/long_run.rs`.

#[path = "address_space/mod.rs"]
mod address_space;
#[path = "stress/budgets.rs"]
mod budgets;
#[path = "stress/checks.rs"]
mod checks;
#[path = "stress/long_run.rs"]
mod long_run;
#[path = "stress/support.rs"]
mod support;

use checks::{check_direction, check_law, check_on_axis, check_reach_bound, check_speed};
use codend::model::TwineLaw;
use codend::net::{CodendSpec, Opening};
use codend::scene::{Inputs, Scene, SolverSettings};
use long_run::long_run;
use nalgebra::Vector3;
use support::*;
use Expect::{Converges, Either, Refused};

/// Nets of the sweeps: the small net; the paper net too in long mode.
fn sweep_nets() -> Vec<CodendSpec> {
    let mut nets = vec![small()];
    if long_mode() {
        nets.push(CodendSpec::paper());
    }
    nets
}

fn name(spec: &CodendSpec) -> String {
    format!("{}x{}", spec.meshes_around, spec.meshes_along)
}

#[test]
fn flow_speeds_from_zero_to_five_metres_per_second() {
    address_space::cap_address_space();
    let speeds = [0.0, 1e-3, 0.1, 1.0, 3.0, 5.0];
    let mut nets = vec![(spec(3, 2), 0.8), (small(), 0.8)];
    if long_mode() {
        nets.push((CodendSpec::paper(), 0.8));
    }
    for (spec, r) in nets {
        let net = name(&spec);
        // Cold: each speed from the initial configuration.
        let mut taut = Vec::new();
        for u in speeds {
            let what = format!("{net} cold at {u} m/s");
            let scene = build(&config(spec, circle(r), axial(u)), Converges, &what).unwrap();
            check_speed(&scene, &what);
            if scene.outputs().slack_twines == 0 {
                taut.push((u, scene.outputs().clone()));
            }
        }
        // More load, more stretch and a longer net (where the shape is determined: no slack).
        for w in taut.windows(2) {
            let ((u0, a), (u1, b)) = (&w[0], &w[1]);
            assert!(
                b.max_stretch > a.max_stretch && b.codend.x > a.codend.x,
                "{net}: {u0} → {u1} m/s did not stretch the net: {a:?} → {b:?}"
            );
        }
        // Warm: through every speed and back, including 5 → 0 and 0 → 5 in one step.
        let mut scene = build(&config(spec, circle(r), axial(1.0)), Converges, &net).unwrap();
        for u in speeds.into_iter().chain([0.0, 5.0, 1.0]) {
            let what = format!("{net} warm to {u} m/s");
            let target = flow_to(&scene, axial(u));
            let recovery = nudged(&scene);
            if attempt(&mut scene, target, Converges, recovery, &what) {
                check_speed(&scene, &what);
            }
        }
    }
}

/// At low speed the sector problem behind the circle's initial guess needs more Newton steps
/// (20×20-row sector, paper law: 394 at 0.1 m/s, 106 at 0.5 m/s; paper net: 227 at 0.1 m/s)
/// than the 100 `src/scene/initial.rs` now allows (it allowed 500); the guess
/// falls back to the cone and the full Newton does not get there in 200 steps.
#[test]
fn cold_solves_at_low_flow_speeds() {
    address_space::cap_address_space();
    let mut cases = vec![(small(), 0.1), (small(), 0.5)];
    if long_mode() {
        cases.extend([(CodendSpec::paper(), 0.1), (CodendSpec::paper(), 0.3)]);
    }
    for (spec, u) in cases {
        let what = format!("{} cold at {u} m/s", name(&spec));
        let scene = build(&config(spec, circle(0.8), axial(u)), Converges, &what).unwrap();
        check_speed(&scene, &what);
        // The circle's guess is its equilibrium: no full Newton step needed (README).
        assert_eq!(scene.last_report().iterations, 0, "{what}");
    }
}

#[test]
fn flow_directions_axial_yawed_and_reversed() {
    address_space::cap_address_space();
    let base = config(small(), circle(0.8), axial(1.0));
    let axial_scene = build(&base, Converges, "20x10 axial").unwrap();
    // One step from axial, in turns of at most 15° (5° beyond 75°) inside the step
    // (`scene/turns.rs`); measured: 45° 281 iterations in 3 turns, 90° 1,130 in 8 (12
    // sub-steps); reversed and 135° start from the mirror image in the opening's plane
    // (`scene/opening_mirror.rs`): reversed is then no change, 135° a step of 45°.
    let mut jumps = vec![(45.0, Converges), (90.0, Converges), (180.0, Converges)];
    if long_mode() {
        jumps.push((135.0, Converges));
    }
    for (deg, expect) in jumps {
        let mut scene = build(&base, Converges, "20x10 axial").unwrap();
        let what = format!("20x10 jump 0° → {deg}°");
        let (target, recovery) = (
            flow_to(&scene, yawed(1.0, deg)),
            flow_to(&scene, axial(1.1)),
        );
        if attempt(&mut scene, target, expect, recovery, &what) {
            check_direction(&scene, deg, &axial_scene, &what);
        }
    }
    // Cold at each direction with the cap raised (measured at 90°: 396 iterations in 9 solves
    // through the axial flow, each within the default cap; 180°: the mirrored axial flow,
    // whose guess is its equilibrium).
    let colds: &[f64] = if long_mode() {
        &[45.0, 90.0, 180.0]
    } else {
        &[90.0, 180.0]
    };
    for &deg in colds {
        let mut c = base.clone();
        c.flow = yawed(1.0, deg).into();
        c.solver.max_iterations = 1000;
        let what = format!("20x10 cold at {deg}°, cap 1000");
        if let Some(scene) = build(&c, Converges, &what) {
            check_direction(&scene, deg, &axial_scene, &what);
        }
    }
    if long_mode() {
        // A 4° ramp to reversed flow (the net blown back through its own opening; measured:
        // every step converges, 92° from the mirror image of 88° in 0 iterations).
        let mut scene = build(&base, Converges, "20x10 axial").unwrap();
        for k in 1..=45 {
            let deg = 4.0 * k as f64;
            let what = format!("20x10 ramp to {deg}°");
            let (target, recovery) = (flow_to(&scene, yawed(1.0, deg)), nudged(&scene));
            if attempt(&mut scene, target, Converges, recovery, &what) {
                check_direction(&scene, deg, &axial_scene, &what);
            }
        }
        let paper = config(CodendSpec::paper(), circle(0.8), axial(1.0));
        let paper_axial = build(&paper, Converges, "100x52 axial").unwrap();
        let mut scene = build(&paper, Converges, "100x52 axial").unwrap();
        let (target, recovery) = (flow_to(&scene, axial(-1.0)), flow_to(&scene, axial(1.1)));
        if attempt(
            &mut scene,
            target,
            Converges,
            recovery,
            "100x52 jump to reversed",
        ) {
            check_direction(&scene, 180.0, &paper_axial, "100x52 reversed");
        }
    }
}

#[test]
fn opening_sizes_up_to_and_beyond_the_reach() {
    address_space::cap_address_space();
    for spec in sweep_nets() {
        let net = name(&spec);
        let reach = spec.max_radius();
        let mut scene = build(&config(spec, circle(0.8), axial(1.0)), Converges, &net).unwrap();
        let mut last_x = f64::INFINITY;
        for (r, expect) in [
            (0.05, Converges),
            (0.2, Converges),
            (0.5, Converges),
            (1.2, Converges),
            (1.5, Converges),
            (0.999 * reach, Converges),
            // At the reach itself the check compares equal numbers: either answer is clean.
            (reach, Either),
            (1.0001 * reach, Refused),
            (1.2 * reach, Refused),
            (3.0 * reach, Refused),
        ] {
            let what = format!("{net} opening 0.8 → … → {r:.4} m (reach {reach:.4} m)");
            let (target, recovery) = (opening_to(&scene, r, r), nudged(&scene));
            if !attempt(&mut scene, target, expect, recovery, &what) {
                continue;
            }
            let o = scene.outputs().clone();
            // The opening knots sit at radius r.
            assert!(
                o.max_radius >= r * (1.0 - 1e-12),
                "{what}: max radius {}",
                o.max_radius
            );
            check_reach_bound(&scene, &what);
            // A wider opening takes more of the twine around it: a shorter net.
            assert!(
                o.codend.x < last_x,
                "{what}: cod-end x {} after {last_x}",
                o.codend.x
            );
            last_x = o.codend.x;
            let cold_config = config(spec, circle(r), scene.inputs().flow);
            let cold = build(&cold_config, Converges, &what).unwrap();
            check_same_equilibrium(&scene, &cold, |p| p, &format!("{what}: warm vs cold"));
        }
    }
}

#[test]
fn flat_ellipses_rectangles_and_four_knots() {
    address_space::cap_address_space();
    for spec in sweep_nets() {
        let net = name(&spec);
        let circle_config = config(spec, circle(0.8), axial(1.0));
        // b/a = 0.05 throughout the flat ones. Measured cold (2026-12-24), the ellipses through
        // the circle (`NetGeometry::round_start_radius`): on 20×10 191 and 221 iterations, the
        // flat rectangle 101; on the paper net 92 and 206, the rectangle 100; from the circle the ellipses converge in 165 and 167 (20×10), 173 and
        // 196 (paper net); the flat four-knot opening through the round one of radius
        // (a + b)/2 in 251 (20×10) and 584 (paper net), where from its own guess it stopped at
        // the cap (0.29 and 0.34 N).
        for (opening, cold_expect) in [
            (Opening::Ellipse { a: 0.8, b: 0.04 }, Converges),
            (Opening::Ellipse { a: 1.5, b: 0.075 }, Converges),
            (Opening::Rectangle { a: 0.8, b: 0.8 }, Converges),
            (Opening::Rectangle { a: 1.2, b: 0.06 }, Converges),
            (Opening::FourKnots { a: 0.8, b: 0.8 }, Converges),
            (Opening::FourKnots { a: 0.8, b: 0.04 }, Converges),
        ] {
            let what = format!("{net} cold {opening:?}");
            let mut cold = build(&config(spec, opening, axial(1.0)), cold_expect, &what);
            if let Some(cold) = &cold {
                check_on_axis(cold, &what);
                check_reach_bound(cold, &what);
            }
            if let Opening::Ellipse { a, b } = opening {
                // The same opening reached from the circle in one step.
                let what = format!("{net} circle 0.8 → ellipse {a} × {b}");
                let mut scene = build(&circle_config, Converges, &net).unwrap();
                let (to, back) = (opening_to(&scene, a, b), flow_to(&scene, axial(1.1)));
                if attempt(&mut scene, to, Converges, back, &what) {
                    check_on_axis(&scene, &what);
                    if let Some(cold) = &cold {
                        check_same_equilibrium(&scene, cold, |p| p, &what);
                    }
                }
            }
            if let Some(scene) = &mut cold {
                let (to, back) = (flow_to(scene, axial(1.1)), flow_to(scene, axial(0.9)));
                attempt(scene, to, Converges, back, &format!("{what}, to 1.1 m/s"));
            }
        }
    }
}

/// `k` scaled from the paper's cubic law to a given k1 (keeps it convex: W'' scales by k1).
fn cubic(k1: f64) -> TwineLaw {
    TwineLaw {
        k: TwineLaw::paper()
            .k
            .iter()
            .map(|k| k * k1 / 2777.0)
            .collect(),
    }
}

#[test]
fn twine_laws_from_very_soft_to_very_stiff() {
    address_space::cap_address_space();
    for (kind, make) in [
        ("linear", TwineLaw::linear as fn(f64) -> TwineLaw),
        ("cubic", cubic),
    ] {
        let mut lengths = Vec::new();
        let k1s = if long_mode() {
            vec![10.0, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7]
        } else {
            vec![10.0, 1e3, 1e5, 1e7]
        };
        for k1 in k1s {
            let law = make(k1);
            // Measured: with k1 ≳ 1e5 N the equilibrium strains (~load/k1 ≲ 3e-7) are so small
            // that a warm step from the net at rest (every twine slack) moved twines across the
            // slack/taut kink of W'' for hundreds of Newton steps and stopped at the cap; a
            // step from rest is now the cold solve at the target (`scene/cold.rs`), and the
            // cold circle converges at every k1: its sector guess (by continuation in the law's
            // stiffness, `scene/initial.rs`) is its equilibrium.
            let mut c = config(small(), circle(0.8), axial(1.0));
            c.law = law.clone();
            let what = format!("20x10 {kind} k1 = {k1:e} N cold at 1 m/s");
            if let Some(mut scene) = build(&c, Converges, &what) {
                check_law(&scene, &law, &what);
                lengths.push((k1, scene.outputs().codend.x));
                let (to, back) = (flow_to(&scene, axial(3.0)), flow_to(&scene, axial(1.1)));
                let what = format!("20x10 {kind} k1 = {k1:e} N, 1 → 3 m/s");
                if attempt(&mut scene, to, Converges, back, &what) {
                    check_law(&scene, &law, &what);
                }
            }
            // From the unloaded net (every twine slack: the Hessian has only the
            // regularisation) to the full load in one step.
            c.flow = [0.0; 3];
            let what = format!("20x10 {kind} k1 = {k1:e} N at rest");
            let mut scene = build(&c, Converges, &what).unwrap();
            let (to, back) = (flow_to(&scene, axial(1.0)), opening_to(&scene, 0.7, 0.7));
            let what = format!("20x10 {kind} k1 = {k1:e} N, 0 → 1 m/s");
            if attempt(&mut scene, to, Converges, back, &what) {
                check_law(&scene, &law, &what);
            }
        }
        // A stiffer twine stretches less: a shorter net.
        for w in lengths.windows(2) {
            assert!(w[1].1 < w[0].1, "{kind}: cod-end x {:?} → {:?}", w[0], w[1]);
        }
    }
}

/// The circle's guess (the sector problem) at k1 = 1e5 N needs ~265 Newton steps on the
/// 20×20-row sector, more than the 100 `src/scene/initial.rs` now allows; the
/// full Newton from the cone then stalls (residual 19 N after 200 iterations).
#[test]
fn stiff_laws_solve_cold_on_the_circle() {
    address_space::cap_address_space();
    for law in [TwineLaw::linear(1e5), cubic(1e5)] {
        let mut c = config(small(), circle(0.8), axial(1.0));
        c.law = law.clone();
        let what = format!("20x10 k = {:?} N cold at 1 m/s", law.k);
        let scene = build(&c, Converges, &what).unwrap();
        check_law(&scene, &law, &what);
    }
}

#[test]
fn nets_from_three_by_two_to_four_hundred_by_two_hundred() {
    address_space::cap_address_space();
    // 3×2 meshes of 1.67 m: 13 nodes, reach 1.92 m.
    let tiny = spec(3, 2);
    let reach = tiny.max_radius();
    let c = config(tiny, circle(0.8), axial(1.0));
    let start = Scene::new(&c, None).unwrap().inputs();
    let at = |a: f64, b: f64| Inputs {
        opening_a: a,
        opening_b: b,
        ..start
    };
    let flow = |flow: Vector3<f64>| Inputs { flow, ..start };
    for (what, target, expect) in [
        ("3x2 1 → 5 m/s", flow(axial(5.0)), Converges),
        ("3x2 yaw 45°", flow(yawed(1.0, 45.0)), Converges),
        ("3x2 reversed", flow(axial(-1.0)), Converges),
        ("3x2 opening 0.05 m", at(0.05, 0.05), Converges),
        (
            "3x2 opening 0.99 reach",
            at(0.99 * reach, 0.99 * reach),
            Converges,
        ),
        (
            "3x2 opening 1.01 reach",
            at(1.01 * reach, 1.01 * reach),
            Refused,
        ),
        ("3x2 ellipse 0.8 × 0.04", at(0.8, 0.04), Converges),
    ] {
        let mut scene = build(&c, Converges, "3x2").unwrap();
        let recovery = flow_to(&scene, axial(1.1));
        attempt(&mut scene, target, expect, recovery, what);
    }
    // Large nets: the circle's cold solve is the sector solution; the warm step pays the
    // symbolic analysis and one factorisation (~1 s at 200×100, ~7 s at 400×200).
    let mut large = vec![
        (spec(200, 100), circle(0.8), true),
        (spec(400, 200), circle(0.8), false),
    ];
    if long_mode() {
        large[1].2 = true;
        let ellipse = Opening::Ellipse { a: 0.8, b: 0.4 };
        large.extend([
            (CodendSpec::paper(), ellipse, true),
            (spec(400, 200), ellipse, true),
        ]);
    }
    for (spec, opening, warm) in large {
        let what = format!("{} {opening:?} cold", name(&spec));
        // Measured on the ellipse: 34 iterations (100×52) and 32 (400×200).
        let Some(mut scene) = build(&config(spec, opening, axial(1.0)), Converges, &what) else {
            continue;
        };
        check_reach_bound(&scene, &what);
        if warm {
            let (to, back) = (flow_to(&scene, axial(1.05)), flow_to(&scene, axial(0.95)));
            attempt(
                &mut scene,
                to,
                Converges,
                back,
                &format!("{what}, then 1.05 m/s"),
            );
        }
    }
}

#[test]
fn abrupt_input_changes_between_steps() {
    address_space::cap_address_space();
    for spec in sweep_nets() {
        let net = name(&spec);
        let mut scene = build(&config(spec, circle(0.8), axial(0.5)), Converges, &net).unwrap();
        for (what, flow, r) in [
            ("0.5 → 3 m/s", 3.0, 0.8),
            ("3 → 0.5 m/s", 0.5, 0.8),
            ("opening 0.8 → 0.3 m", 0.5, 0.3),
            ("opening 0.3 → 0.8 m", 0.5, 0.8),
            ("0.5 → 3 m/s and 0.8 → 0.3 m", 3.0, 0.3),
            ("3 → 0.5 m/s and 0.3 → 0.8 m", 0.5, 0.8),
        ] {
            let what = format!("{net} {what}");
            let target = Inputs {
                flow: axial(flow),
                opening_a: r,
                opening_b: r,
                ..scene.inputs()
            };
            let recovery = nudged(&scene);
            attempt(&mut scene, target, Converges, recovery, &what);
            // The equilibrium does not depend on the path: the same as a cold solve.
            let cold = build(&config(spec, circle(r), axial(flow)), Converges, &what).unwrap();
            check_same_equilibrium(&scene, &cold, |p| p, &what);
        }
    }
}

#[test]
fn a_failed_step_leaves_the_last_equilibrium_intact() {
    address_space::cap_address_space();
    let mut scene = build(
        &config(small(), circle(0.8), axial(1.0)),
        Converges,
        "20x10",
    )
    .unwrap();
    let good = scene.settings();
    let target = opening_to(&scene, 0.3, 0.3);
    // Forced: 3 iterations per solve where this jump needs tens, with and without continuation.
    for depth in [0, 3] {
        let what = format!("20x10 0.8 → 0.3 m, cap 3, continuation depth {depth}");
        scene.set_settings(SolverSettings {
            max_iterations: 3,
            max_continuation_depth: depth,
            ..good
        });
        // Without the lagged factorisation of earlier steps the solve depends on the state
        // alone (as after an FMU state restore), so the failure can be repeated exactly.
        scene.forget_solver_history();
        let before = scene.state().clone();
        let first = step(&mut scene, target);
        check_step(&scene, &before, &target, &first, Refused, &what);
        report_line(&what, &first);
        let message = first.result.as_ref().unwrap_err().to_string();
        assert!(
            message.contains("iteration cap reached"),
            "{what}: {message}"
        );
        // Restored, the same step fails the same way.
        scene.restore(&before).unwrap();
        scene.forget_solver_history();
        let again = step(&mut scene, target);
        check_step(&scene, &before, &target, &again, Refused, &what);
        assert_eq!(
            again.result.unwrap_err().to_string(),
            message,
            "{what}: not repeatable"
        );
    }
    // With the caps back the same step converges, to the cold equilibrium.
    scene.set_settings(good);
    let recovery = nudged(&scene);
    attempt(&mut scene, target, Converges, recovery, "20x10 0.8 → 0.3 m");
    let cold = build(
        &config(small(), circle(0.3), axial(1.0)),
        Converges,
        "cold 0.3",
    )
    .unwrap();
    check_same_equilibrium(&scene, &cold, |p| p, "after the failures");
}

#[test]
fn ten_thousand_slowly_varying_steps_do_not_drift_or_grow() {
    address_space::cap_address_space();
    // 12×6 meshes of 0.42 m (145 nodes): ~1.6 ms a step with the opening moving.
    long_run(spec(12, 6), 10_000, true);
    if long_mode() {
        long_run(small(), 10_000, true);
        // On the paper net a moving opening costs ~0.15 s a step, a yaw ~0.08 s (a
        // factorisation each): the speed alone (~0.012 s a step) keeps the run to minutes.
        long_run(CodendSpec::paper(), 10_000, false);
    }
}
