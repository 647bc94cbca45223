//! Cold starts at a yawed flow (issue 12): a flow more than 15° off the axis is reached from the
//! axial flow of the same speed by warm steps that turn it (`scene/cold.rs`), where the solve
//! from the guess at the yawed flow stops at the iteration cap. Checked against that direct
//! solve given the iterations it needs: the same equilibrium.

mod common;

use codend::model::LoadModel;
use codend::net::{CodendSpec, Opening};
use codend::scene::{ColdStart, NetSource, Scene, SceneConfig, SolverSettings};
use common::largest_gap;

/// Tolerance of both solves, N.
const TIGHT: f64 = 1e-9;

/// How far the two equilibria may be apart, m, under the paper's dead loads: 92 (45°) to 234
/// (90°) of the net's 800 twines are slack there, and a knot held by slack or barely taut
/// twines is held across its load by nothing of first order, so where each solve stops along
/// those soft directions is its own path's: measured 4.9e-9 and 1.1e-8 m, the same at 1e-8
/// and 1e-9 N (not a tolerance effect). Bound: 5× the largest.
const SAME_UNDER_DEAD_LOADS: f64 = 5e-8;

/// The same under Morison drag, which turns with the twines and holds those knots: each solve
/// within 1e-9 N, measured 9e-12 m apart. Bound: 10× that.
const SAME_UNDER_MORISON: f64 = 1e-10;

fn config(loads: LoadModel, degrees: f64, cold_start: ColdStart, cap: usize) -> SceneConfig {
    let t = degrees.to_radians();
    SceneConfig {
        // The stress suite's 20×10 net of 0.25 m meshes.
        net: NetSource::Codend(CodendSpec {
            meshes_around: 20,
            meshes_along: 10,
            mesh_side: 0.25,
        }),
        opening: Opening::Ellipse { a: 0.8, b: 0.8 },
        loads,
        flow: [t.cos(), t.sin(), 0.0],
        solver: SolverSettings {
            tolerance: TIGHT,
            cold_start,
            max_iterations: cap,
            ..Default::default()
        },
        ..Default::default()
    }
}

#[test]
fn a_yawed_flow_starts_cold_through_the_axial_flow_at_the_direct_solves_equilibrium() {
    for (loads, degrees, same) in [
        (LoadModel::paper(), 45.0, SAME_UNDER_DEAD_LOADS),
        (LoadModel::paper(), 90.0, SAME_UNDER_DEAD_LOADS),
        (LoadModel::morison(), 45.0, SAME_UNDER_MORISON),
        (LoadModel::morison(), 60.0, SAME_UNDER_MORISON),
    ] {
        let what = format!("{loads:?} at {degrees}°");
        // At the default iteration cap (200 per solve).
        let routed = Scene::new(&config(loads, degrees, ColdStart::Auto, 200), None)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let report = routed.last_report();
        assert!(report.substeps > 2, "{what}: not routed ({report:?})");
        assert!(routed.outputs().residual <= TIGHT, "{what}: {report:?}");
        let direct = Scene::new(&config(loads, degrees, ColdStart::Direct, 5000), None)
            .unwrap_or_else(|e| panic!("{what}, direct: {e}"));
        let gap = largest_gap(routed.positions(), direct.positions());
        assert!(gap <= same, "{what}: {gap:e} m apart");
    }
}

#[test]
fn the_paper_loads_at_forty_five_degrees_stop_at_the_cap_without_the_route() {
    // What the route is for: the solve from the guess at 45° needs more than the default 200
    // iterations (measured: 667).
    let direct = Scene::new(
        &config(LoadModel::paper(), 45.0, ColdStart::Direct, 200),
        None,
    );
    assert!(direct.is_err());
}
