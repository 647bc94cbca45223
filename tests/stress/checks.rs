//! The checks of the stress sweeps, on top of the contract every step keeps
//! (`support::attempt`): the cod-end within the reach of its twines, on the axis of a
//! mirror-symmetric scene, what a flow speed and a flow direction imply for the equilibrium,
//! and the largest tension of a twine law.

use crate::support::*;
use codend::model::TwineLaw;
use codend::scene::Scene;
use nalgebra::Vector3;

/// The cod-end is `2M` twines from the opening, so no further along x than `2M l0 t_max`
/// (1e-12 relative for the rounding of the stretches).
pub fn check_reach_bound(scene: &Scene, what: &str) {
    let spec = scene.codend().expect("a generated cod-end").spec;
    let o = scene.outputs();
    let bound = spec.rows() as f64 * spec.mesh_side * o.max_stretch * (1.0 + 1e-12);
    assert!(
        o.codend.norm() <= bound,
        "{what}: cod-end at {:?}, beyond the {bound} m its twines reach",
        o.codend
    );
}

/// With a mirror-symmetric opening and load, the unique (certified) equilibrium is symmetric:
/// the cod-end node, which each mirror maps onto itself, lies on the axis.
pub fn check_on_axis(scene: &Scene, what: &str) {
    if let Some(d) = distance_bound(scene) {
        let c = scene.outputs().codend;
        assert!(
            c.y.abs() <= d && c.z.abs() <= d,
            "{what}: cod-end {c:?} off the axis by more than the error bound {d:e} m"
        );
    }
}

pub fn check_speed(scene: &Scene, what: &str) {
    check_reach_bound(scene, what);
    if scene.inputs().flow == Vector3::zeros() {
        // No flow, no load at all: the equilibrium is the unloaded net (balance: F ≈ 0).
        let o = scene.outputs();
        assert_eq!(o.applied_load, Vector3::zeros(), "{what}");
        // Only twine energy is left, and it is never negative.
        assert!(
            o.energy >= 0.0,
            "{what}: energy {} J without loads",
            o.energy
        );
        let n_free = scene.net().free_count() as f64;
        assert!(
            o.opening_force.norm() <= n_free * o.residual,
            "{what}: {o:?}"
        );
    }
}

pub fn check_direction(scene: &Scene, deg: f64, axial_scene: &Scene, what: &str) {
    let x = scene.outputs().codend.x;
    if deg == 180.0 {
        // Reversed flow is the axial problem mirrored in the opening plane.
        assert!(
            x < 0.0,
            "{what}: cod-end x = {x} m; reversed flow must blow it through"
        );
        check_same_equilibrium(scene, axial_scene, mirror_x, what);
    } else if deg == 90.0 {
        // Flow in the opening plane: the problem is its own mirror image.
        check_same_equilibrium(scene, scene, mirror_x, what);
    } else if (deg - 90.0).abs() > 10.0 {
        // The net trails downstream of its opening.
        let downstream = deg.to_radians().cos().signum();
        assert!(x * downstream > 0.0, "{what}: cod-end x = {x} m at {deg}°");
    }
    check_reach_bound(scene, what);
}

/// The largest tension is the law's tension at the largest stretch (by hand, (2.7)).
pub fn check_law(scene: &Scene, law: &TwineLaw, what: &str) {
    let o = scene.outputs();
    let s = (o.max_stretch - 1.0).max(0.0);
    let by_hand: f64 = law
        .k
        .iter()
        .enumerate()
        .map(|(p, k)| k * s.powi(p as i32 + 1))
        .sum();
    // The strain s = t − 1 carries ε of the stretch t: a tension error ≲ 4ε·t·Σ p|k_p|.
    let k_sum: f64 = law
        .k
        .iter()
        .enumerate()
        .map(|(p, k)| (p + 1) as f64 * k.abs())
        .sum();
    let bound = 4.0 * EPS * o.max_stretch * k_sum + 4.0 * EPS * o.max_tension;
    assert!(
        (o.max_tension - by_hand).abs() <= bound,
        "{what}: max tension {} N at stretch {}, the law gives {by_hand} N",
        o.max_tension,
        o.max_stretch
    );
    check_reach_bound(scene, what);
}
