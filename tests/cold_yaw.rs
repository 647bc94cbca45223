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
