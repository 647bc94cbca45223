//! Cold starts at a yawed flow (issue 12): a flow more than 15° off the axis is reached from the
//! axial flow of the same speed by warm steps that turn it (`scene/cold.rs`), where the solve
//! from the guess at the yawed flow stops at the iteration cap. Checked against that direct
//! solve given the iterations it needs: the same equilibrium.

mod common;

use codend::model::LoadModel;
use codend::scene::{ColdStart, Scene};
use common::cold_start::{config, SAME_UNDER_DEAD_LOADS, SAME_UNDER_MORISON, TIGHT};
use common::largest_gap;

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

/// How far two equilibria under Morison drag at 90° may be apart, m: the net lies almost in
/// the opening's plane with 204 of its 800 twines slack, so where a solve stops along the soft
/// directions is the tolerance times their compliance: solves along different paths measured
/// 6.6e-6 m apart at 1e-6 N, and 3.7e-10 and 3.0e-9 m at 1e-9 N (at most 6.6 m/N). Bound:
/// 10 m/N times the tolerance.
const SAME_ACROSS_THE_AXIS: f64 = 10.0 * TIGHT;

#[test]
fn morison_drag_across_the_axis_starts_cold_at_the_equilibrium_of_a_slow_turn() {
    // The direct solve at 90° stops at the cap (0.32 N after 200 iterations), and the route in
    // turns of 15° failed at its last (75° → 90°); beyond 75° it now turns by 5°. Checked
    // against another path: warm steps of 10° from the axial flow.
    let c = config(LoadModel::morison(), 90.0, ColdStart::Auto, 200);
    let routed = Scene::new(&c, None).unwrap_or_else(|e| panic!("routed: {e}"));
    assert!(routed.outputs().residual <= TIGHT);
    let mut turned = Scene::new(
        &config(LoadModel::morison(), 0.0, ColdStart::Auto, 200),
        None,
    )
    .expect("axial");
    for k in 1..=9 {
        let mut target = turned.inputs();
        let t = (10.0 * k as f64).to_radians();
        target.flow = nalgebra::Vector3::new(t.cos(), t.sin(), 0.0);
        if k == 9 {
            target.flow = routed.inputs().flow;
        }
        turned
            .update(target)
            .unwrap_or_else(|e| panic!("turn to {}°: {e}", 10 * k));
    }
    let gap = largest_gap(routed.positions(), turned.positions());
    assert!(gap <= SAME_ACROSS_THE_AXIS, "{gap:e} m apart");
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
