//! The mirror in the opening's plane (issue 12): a flow that runs back through the opening is
//! solved as the mirrored flow, which runs into the net, and mirrored back
//! (`scene/opening_mirror.rs`), cold and in a warm step. Checked against the direct solve of
//! the flow itself (given the iterations it needs): the same equilibrium; the mirror image
//! exact (the same bits but the sign of x); never taken where the loads do not keep the mirror
//! (the catch).

mod common;

use codend::model::LoadModel;
use codend::scene::{CatchSettings, ColdStart, Inputs, Scene, SceneError};
use common::cold_start::{config, SAME_UNDER_DEAD_LOADS, SAME_UNDER_MORISON, TIGHT};
use common::largest_gap;
use nalgebra::Vector3;

/// Rounding of a knot's position, m: a few ulps of coordinates up to ~5 m.
const ROUNDING: f64 = 8.0 * f64::EPSILON * 5.0;

fn mirrored(p: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-p.x, p.y, p.z)
}

/// `b` is the mirror image of `a` bit for bit: the free knots' x negated, the rest equal.
fn assert_mirror_images(a: &Scene, b: &Scene, what: &str) {
    let fixed = &a.net().fixed;
    for (i, (p, q)) in a.positions().iter().zip(b.positions()).enumerate() {
        let image = if fixed[i] { *p } else { mirrored(p) };
        assert_eq!(image, *q, "{what}: knot {i}");
    }
}

#[test]
fn a_flow_back_through_the_opening_starts_cold_at_the_direct_solves_equilibrium() {
    for (loads, degrees, same) in [
        (LoadModel::paper(), 180.0, SAME_UNDER_DEAD_LOADS),
        (LoadModel::morison(), 180.0, SAME_UNDER_MORISON),
        (LoadModel::morison(), 135.0, SAME_UNDER_MORISON),
    ] {
        let what = format!("{loads:?} at {degrees}°");
        let by_mirror = Scene::new(&config(loads, degrees, ColdStart::Auto, 200), None)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let report = by_mirror.last_report();
        assert!(report.reflected, "{what}: not mirrored ({report:?})");
        assert!(by_mirror.outputs().residual <= TIGHT, "{what}: {report:?}");
        if degrees == 180.0 {
            // Reversed flow mirrored is the axial flow: the axial cold solve's work (the
            // circle's guess is its equilibrium to the paper loads' 1e-9 N; Morison drag takes
            // a few Newton steps more).
            let axial = Scene::new(&config(loads, 0.0, ColdStart::Auto, 200), None).unwrap();
            let iterations = axial.last_report().iterations;
            assert_eq!(report.iterations, iterations, "{what}: {report:?}");
            assert!(loads != LoadModel::paper() || iterations == 0, "{what}");
        }
        let direct = Scene::new(&config(loads, degrees, ColdStart::Direct, 5000), None)
            .unwrap_or_else(|e| panic!("{what}, direct: {e}"));
        assert!(!direct.last_report().reflected, "{what}");
        let gap = largest_gap(by_mirror.positions(), direct.positions());
        assert!(gap <= same, "{what}: {gap:e} m apart");
    }
}

#[test]
fn the_cold_solve_at_a_turned_back_flow_is_the_mirror_image_of_the_turned_flows() {
    // Under the paper's loads the direct solve at 135° stops at the cap (measured: 0.65 N
    // after 200 iterations); the mirror image of the 45° equilibrium is exact.
    for loads in [LoadModel::paper(), LoadModel::morison()] {
        let what = format!("{loads:?}");
        let back = Scene::new(&config(loads, 135.0, ColdStart::Auto, 200), None)
            .unwrap_or_else(|e| panic!("{what} at 135°: {e}"));
        // The mirrored flow exactly (cos 45° and −cos 135° differ in the last bit).
        let mut c = config(loads, 135.0, ColdStart::Auto, 200);
        c.flow[0] = -c.flow[0];
        let ahead = Scene::new(&c, None).unwrap_or_else(|e| panic!("{what} at 45°: {e}"));
        assert!(back.last_report().reflected && !ahead.last_report().reflected);
        assert_mirror_images(&ahead, &back, &what);
        let (a, b) = (ahead.outputs(), back.outputs());
        assert_eq!(a.residual, b.residual, "{what}");
        assert_eq!(mirrored(&a.opening_force), b.opening_force, "{what}");
        assert_eq!(mirrored(&a.applied_load), b.applied_load, "{what}");
        assert_eq!(a.max_stretch, b.max_stretch, "{what}");
    }
}

#[test]
fn a_warm_step_to_the_reversed_flow_starts_from_the_mirror_image() {
    for (loads, same) in [
        (LoadModel::paper(), SAME_UNDER_DEAD_LOADS),
        (LoadModel::morison(), SAME_UNDER_MORISON),
    ] {
        let what = format!("{loads:?}");
        let mut scene = Scene::new(&config(loads, 0.0, ColdStart::Auto, 200), None).unwrap();
        let axial = Scene::new(&config(loads, 0.0, ColdStart::Auto, 200), None).unwrap();
        let reversed = Inputs {
            flow: Vector3::new(-1.0, 0.0, 0.0),
            ..scene.inputs()
        };
        let report = scene.update(reversed).unwrap();
        assert!(
            report.reflected && report.iterations == 0,
            "{what}: {report:?}"
        );
        // The step starts from the mirror image, made symmetric in z = 0 by the fold of the
        // half it solves on (the mean of each knot and its mirror's image: an ulp).
        let image: Vec<Vector3<f64>> = axial.positions().iter().map(mirrored).collect();
        let gap = largest_gap(&image, scene.positions());
        assert!(gap <= ROUNDING, "{what}: {gap:e} m from the image");
        let direct = Scene::new(&config(loads, 180.0, ColdStart::Direct, 5000), None).unwrap();
        let gap = largest_gap(scene.positions(), direct.positions());
        assert!(gap <= same, "{what}: {gap:e} m from the direct solve");
        // And back.
        let report = scene.update(axial.inputs()).unwrap();
        assert!(
            report.reflected && report.iterations == 0,
            "{what}: {report:?}"
        );
        let gap = largest_gap(scene.positions(), axial.positions());
        assert!(
            gap <= ROUNDING,
            "{what}: {gap:e} m back from the axial equilibrium"
        );
        // A turn within the half-space in front of the opening is a plain step.
        let turned = Inputs {
            flow: Vector3::new(0.9, 0.1, 0.0),
            ..scene.inputs()
        };
        assert!(!scene.update(turned).unwrap().reflected, "{what}");
    }
}

#[test]
fn the_catch_is_never_mirrored() {
    // The catch's pressure pushes out of the faces by their winding, which a mirror reverses:
    // the mirror image of an equilibrium with a catch is not one.
    let mut c = config(LoadModel::paper(), 0.0, ColdStart::Auto, 200);
    c.catch = CatchSettings {
        blocked_meshes: 3.0,
        ..Default::default()
    };
    c.solver.tolerance = 1e-6;
    let mut scene = Scene::new(&c, None).unwrap();
    let reversed = Inputs {
        flow: Vector3::new(-1.0, 0.0, 0.0),
        ..scene.inputs()
    };
    let report = match scene.update(reversed) {
        Ok(report) | Err(SceneError::NotConverged(report)) => report,
        Err(e) => panic!("{e}"),
    };
    assert!(!report.reflected, "{report:?}");
    c.flow = [-1.0, 0.0, 0.0];
    let report = match Scene::new(&c, None) {
        Ok(scene) => scene.last_report(),
        Err(SceneError::NotConverged(report)) => report,
        Err(e) => panic!("{e}"),
    };
    assert!(!report.reflected, "{report:?}");
}
