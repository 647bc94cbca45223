//! The quarter reduction (issue 12: solve the half or the quarter net): the diamond net with an
//! even number of meshes around is mirror symmetric in y = 0 as well as in z = 0, and a scene
//! that keeps both (an axial flow on an ellipse) is solved for one knot of each orbit of the
//! two mirrors. Checked here: the energy folded on both mirrors against finite differences of
//! its own values and against the whole net's; the quarter's equilibria, warm steps and
//! tangents against the whole net's; and each mirror dropped exactly when an input breaks it.

mod common;

use codend::model::{LoadModel, Parity, TotalEnergy};
use codend::net::{reflect_in, Codend, Mirror};
use codend::scene::Inputs;
use common::symmetric::{
    assert_folded_is_whole, reduced_and_whole, step_both, ELLIPSE, EXACT, H, SAME_EQUILIBRIUM,
    TIGHT,
};
use common::{dense_hessian, fd_gradient, fd_hessian, gradient, largest_gap};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// The net's two mirrors, z = 0 first.
fn mirrors(codend: &Codend) -> Vec<Mirror> {
    [2, 1]
        .into_iter()
        .map(|axis| Mirror::in_plane(&codend.net, axis).expect("an even diamond net"))
        .collect()
}

/// The small cod-end (16 meshes around) on the ellipse under the paper's loads at an axial
/// flow, its energy folded on both mirrors, at a random symmetric displacement of ~1 mm.
fn quarter_case(seed: u64) -> (Codend, TotalEnergy, Vec<f64>) {
    let (codend, mut energy) = common::small_codend_energy(ELLIPSE, EXACT);
    let net = &codend.net;
    let radial: Vec<_> = (0..net.nodes.len())
        .map(|i| codend.radial_direction(i))
        .collect();
    let mut loads = vec![Vector3::zeros(); net.nodes.len()];
    LoadModel::paper().nodal_loads(net, &radial, Vector3::x(), &mut loads);
    energy.set_loads(&loads);
    energy.set_mirrors(&mirrors(&codend));
    let mut rng = SmallRng::seed_from_u64(seed);
    let z = (0..energy.dim())
        .map(|_| rng.gen_range(-1e-3..1e-3))
        .collect();
    (codend, energy, z)
}

#[test]
fn the_quarter_folded_energy_has_the_gradient_and_hessian_of_its_own_values() {
    for (seed, parity) in [(0, Parity::Even), (1, Parity::Odd), (2, Parity::OddInY)] {
        let (_, mut energy, z) = quarter_case(seed);
        assert_eq!(energy.mirror_planes(), 2);
        energy.set_parity(parity);
        let g = gradient(&energy, &z);
        let fd = fd_gradient(&energy, &z, H);
        let scale = g.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
        for (j, (a, e)) in g.iter().zip(&fd).enumerate() {
            // Central differences: truncation h²·I'''/6 and rounding ε·|I|/h, both ≪ 1e-6.
            assert!(
                (a - e).abs() <= 1e-6 * scale,
                "{parity:?} gradient {j}: {a} against {e}"
            );
        }
        let h = dense_hessian(&energy, &z);
        let fd = fd_hessian(&energy, &z, H);
        let scale = h.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
        for i in 0..h.nrows() {
            for j in 0..h.ncols() {
                // A component held at 0 on a plane keeps its diagonal, which no difference sees.
                if i == j && g[i] == 0.0 && fd[(i, j)] == 0.0 {
                    continue;
                }
                // As for the full Hessian (tests/derivatives.rs): truncation and rounding of
                // the differenced gradient are below 1e-7 of the largest entry.
                assert!(
                    (h[(i, j)] - fd[(i, j)]).abs() <= 1e-6 * scale,
                    "{parity:?} Hessian ({i}, {j}): {} against {}",
                    h[(i, j)],
                    fd[(i, j)]
                );
            }
        }
    }
}

#[test]
fn the_quarter_unknowns_move_the_net_symmetrically_in_both_planes() {
    let (codend, energy, z) = quarter_case(7);
    let p = common::positions_of(&energy, &z);
    for m in mirrors(&codend) {
        for (i, q) in p.iter().enumerate() {
            let gap = (q - reflect_in(m.axis(), &p[m.image(i)])).norm();
            // Free knots exactly mirror images; the fixed ones to the rounding of the
            // opening's trigonometric formulas.
            let bound = if codend.net.fixed[i] { 1e-15 } else { 0.0 };
            assert!(gap <= bound, "mirror {} knot {i}: {gap:e} m", m.axis());
        }
    }
    // Three unknowns per orbit of free knots under the two mirrors (counted here from the
    // maps): a quarter of the net's, and a little more for the knots on the planes.
    let [z, y] = [&mirrors(&codend)[0], &mirrors(&codend)[1]];
    let orbits = (0..codend.net.nodes.len())
        .filter(|&i| !codend.net.fixed[i])
        .filter(|&i| i <= z.image(i) && i <= y.image(i) && i <= z.image(y.image(i)))
        .count();
    assert_eq!(energy.dim(), 3 * orbits);
    assert!(
        4 * orbits < 3 * codend.net.free_count() / 2,
        "{orbits} orbits"
    );
}

#[test]
fn the_quarter_folded_energy_is_the_whole_nets_on_every_even_net() {
    // Small nets put knots on both planes at once (the cod-end node always: its orbit is one
    // knot, both its y and z held at 0) and close into the cod-end node with pairs of twines
    // with the same ends; the fold must count each twine of each orbit.
    for (around, along) in [(4, 2), (6, 4), (8, 5), (16, 8), (50, 26)] {
        assert_folded_is_whole(around, along, |net| {
            [2, 1]
                .into_iter()
                .map(|axis| Mirror::in_plane(net, axis).expect("an even diamond net"))
                .collect()
        });
    }
}

#[test]
fn an_axial_scene_solves_the_quarter_net_to_the_whole_nets_equilibrium() {
    let axial = Vector3::new(1.0, 0.0, 0.0);
    for (loads, blocked) in [
        (LoadModel::paper(), 0.0),
        (LoadModel::morison(), 0.0),
        (LoadModel::morison(), 2.0),
    ] {
        let (mut quarter, mut whole) = reduced_and_whole(loads, blocked, axial);
        assert_eq!(quarter.last_report().mirror_planes, 2, "{loads:?}");
        assert_eq!(whole.last_report().mirror_planes, 0);
        for scene in [&quarter, &whole] {
            assert!(
                scene.outputs().residual <= TIGHT,
                "{:?}",
                scene.last_report()
            );
        }
        let gap = largest_gap(quarter.positions(), whole.positions());
        assert!(gap <= SAME_EQUILIBRIUM, "{loads:?}: {gap:e} m apart");
        // Warm steps that keep both mirrors (speed, opening), then break each in turn: a flow
        // in the x–z plane keeps the mirror in y = 0, one in the x–y plane the one in z = 0.
        let steps = [
            (Vector3::new(1.1, 0.0, 0.0), 0.01, 2),
            (Vector3::new(1.1, 0.0, 0.08), 0.0, 1),
            (Vector3::new(1.1, 0.08, 0.0), 0.0, 1),
            (Vector3::new(1.1, 0.05, 0.05), 0.0, 0),
            (Vector3::new(1.0, 0.0, 0.0), -0.01, 2),
        ];
        for (k, (flow, da, planes)) in steps.into_iter().enumerate() {
            let inputs = Inputs {
                flow,
                opening_a: quarter.inputs().opening_a + da,
                ..quarter.inputs()
            };
            let gap = step_both(&mut quarter, &mut whole, inputs);
            assert_eq!(
                quarter.last_report().mirror_planes,
                planes,
                "{loads:?} step {k} at {flow:?}"
            );
            assert!(
                gap <= SAME_EQUILIBRIUM,
                "{loads:?} step {k}: {gap:e} m apart"
            );
        }
    }
}

#[test]
fn a_random_flow_keeps_exactly_the_mirrors_it_does_not_cross() {
    let mut rng = SmallRng::seed_from_u64(21);
    let (mut scene, mut whole) =
        reduced_and_whole(LoadModel::paper(), 0.0, Vector3::new(1.0, 0.0, 0.0));
    for k in 0..6 {
        // Each cross component zero or random, independently.
        let mut cross = || {
            if rng.gen_bool(0.5) {
                0.0
            } else {
                rng.gen_range(-0.2..0.2)
            }
        };
        let flow = Vector3::new(1.02 + 0.02 * k as f64, cross(), cross());
        let inputs = Inputs {
            flow,
            ..scene.inputs()
        };
        let gap = step_both(&mut scene, &mut whole, inputs);
        let kept = usize::from(flow.y == 0.0) + usize::from(flow.z == 0.0);
        assert_eq!(
            scene.last_report().mirror_planes,
            kept,
            "step {k} at {flow:?}"
        );
        assert!(
            gap <= SAME_EQUILIBRIUM,
            "step {k} at {flow:?}: {gap:e} m apart"
        );
        // What a reduction across a crossed plane would have lost: the shape is not
        // symmetric there.
        let codend = Codend::new(common::small_spec(), ELLIPSE).unwrap();
        for (m, cross) in mirrors(&codend).iter().zip([flow.z, flow.y]) {
            if cross != 0.0 {
                assert!(m.asymmetry(scene.positions()) > 1e-5, "step {k}");
            }
        }
    }
}

#[test]
fn the_tangent_of_a_quarter_scene_is_the_whole_nets_in_every_direction() {
    for loads in [LoadModel::paper(), LoadModel::morison()] {
        let (mut quarter, mut whole) = reduced_and_whole(loads, 0.0, Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(quarter.last_report().mirror_planes, 2);
        // Along the axis and the opening (kept by both mirrors), then across each plane (the
        // quarter solves those on the displacements the mirror across it reverses), then all.
        let changes = [
            (Vector3::new(0.1, 0.0, 0.0), 0.0, 0.0),
            (Vector3::zeros(), 0.01, 0.0),
            (Vector3::zeros(), 0.0, 0.01),
            (Vector3::new(0.0, 0.1, 0.0), 0.0, 0.0),
            (Vector3::new(0.0, 0.0, 0.1), 0.0, 0.0),
            (Vector3::new(0.05, -0.1, 0.07), 0.01, -0.005),
        ];
        for (flow, a, b) in changes {
            let change = Inputs {
                flow,
                opening_a: a,
                opening_b: b,
                blocked_meshes: 0.0,
            };
            let t = quarter.tangent(&change).unwrap();
            let u = whole.tangent(&change).unwrap();
            let size = u.iter().map(|v| v.norm()).fold(0.0, f64::max);
            // As in tests/symmetry.rs: both solved to 1e-12 relative (the tangent's Krylov
            // accuracy) at equilibria ~1e-12 m apart, amplified by the stiff first twines;
            // and absolutely: each solve stops at 1e-12 of its right-hand side (the loads'
            // change, < 1 N here) times the softest mode's compliance (~1 m/N), 1e-12 m, with
            // a margin of 10 (measured: at most 7e-13 m, Morison along flow.x, whose motion is
            // the smallest, 2.5e-5 m).
            let gap = largest_gap(&t, &u);
            assert!(
                gap <= 1e-9 * size + 1e-11,
                "{loads:?} along {change:?}: {gap:e} against {size:e}"
            );
        }
    }
}
