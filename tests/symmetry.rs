//! The mirror reduction (issue 12: skip what a symmetric scene does not need): the folded
//! energy's derivatives against finite differences of its own values, the reduced solve
//! against the full solve on symmetric scenes, and the full net wherever an input breaks the
//! symmetry.

mod common;

use codend::model::{KnotBending, LoadModel, Parity, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{reflect, Codend, MeshType, Mirror, NetFile, Opening};
use codend::scene::{Inputs, NetSource, Scene, SceneConfig, Symmetry};
use common::symmetric::{
    assert_folded_is_whole, config, reduced_and_whole, ELLIPSE, EXACT, H, SAME_EQUILIBRIUM, TIGHT,
};
use common::{dense_hessian, fd_gradient, fd_hessian, gradient, largest_gap, small_codend_energy};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// The small cod-end on the ellipse and its (unfolded, unregularised) energy under the
/// paper's loads at a flow yawed 20° in the x–y plane, referenced at the cone.
fn yawed_energy() -> (Codend, TotalEnergy) {
    let (codend, mut energy) = small_codend_energy(ELLIPSE, EXACT);
    let yaw = 20f64.to_radians();
    let flow = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let net = &codend.net;
    let radial: Vec<_> = (0..net.nodes.len())
        .map(|i| codend.radial_direction(i))
        .collect();
    let mut loads = vec![Vector3::zeros(); net.nodes.len()];
    LoadModel::paper().nodal_loads(net, &radial, flow, &mut loads);
    energy.set_loads(&loads);
    (codend, energy)
}

/// The small cod-end's energy on the ellipse under a flow yawed 20° in the x–y plane (which
/// keeps the mirror z → −z), folded, at a random symmetric displacement of ~1 mm.
fn folded_case(seed: u64) -> (TotalEnergy, Vec<f64>, Mirror) {
    let (codend, mut energy) = yawed_energy();
    let mirror = Mirror::of(&codend.net).expect("the cod-end on an ellipse is mirror symmetric");
    energy.set_mirror(Some(&mirror));
    let mut rng = SmallRng::seed_from_u64(seed);
    let z = (0..energy.dim())
        .map(|_| rng.gen_range(-1e-3..1e-3))
        .collect();
    (energy, z, mirror)
}

#[test]
fn the_folded_energy_has_the_gradient_and_hessian_of_its_own_values() {
    for (seed, parity) in [
        (0, Parity::Even),
        (1, Parity::Even),
        (2, Parity::Odd),
        (3, Parity::Odd),
    ] {
        let (mut energy, z, _) = folded_case(seed);
        energy.set_parity(parity);
        let g = gradient(&energy, &z);
        let fd = fd_gradient(&energy, &z, H);
        let scale = g.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
        for (j, (a, e)) in g.iter().zip(&fd).enumerate() {
            // Central differences: truncation h²·I'''/6 and rounding ε·|I|/h, both ≪ 1e-6.
            assert!(
                (a - e).abs() <= 1e-6 * scale,
                "gradient {j}: {a} against {e}"
            );
        }
        assert_hessian_of_the_gradient(&energy, &z, &g);
    }
}

/// The folded energy's Hessian at `z` (gradient `g` there) against central differences of its
/// gradient.
fn assert_hessian_of_the_gradient(energy: &TotalEnergy, z: &[f64], g: &[f64]) {
    let h = dense_hessian(energy, z);
    let fd = fd_hessian(energy, z, H);
    let scale = h.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
    for i in 0..h.nrows() {
        for j in 0..h.ncols() {
            // The kept diagonal of a plane node's z (its gradient is 0 by construction) is the
            // one entry no difference sees.
            if i == j && g[i] == 0.0 && fd[(i, j)] == 0.0 {
                continue;
            }
            let (a, e) = (h[(i, j)], fd[(i, j)]);
            // As for the full Hessian (tests/derivatives.rs): truncation and rounding of the
            // differenced gradient are below 1e-7 of the largest entry.
            assert!(
                (a - e).abs() <= 1e-6 * scale,
                "Hessian ({i}, {j}): {a} against {e}"
            );
        }
    }
}

#[test]
fn the_folded_unknowns_move_the_net_symmetrically_and_measure_its_largest_force() {
    let (energy, z, mirror) = folded_case(7);
    let p = common::positions_of(&energy, &z);
    // Free knots exactly mirror images; the fixed ones stay where the opening put them, mirror
    // images to the rounding of its trigonometric formulas.
    let net = Codend::new(common::small_spec(), ELLIPSE).unwrap().net;
    for (i, q) in p.iter().enumerate() {
        let gap = (q - reflect(&p[mirror.image(i)])).norm();
        if net.fixed[i] {
            assert!(gap <= 1e-15, "fixed knot {i}: {gap:e} m");
        } else {
            assert_eq!(gap, 0.0, "free knot {i}");
        }
    }
    // The same energy unfolded, at the same (symmetric) positions.
    let (_, mut full) = yawed_energy();
    full.set_reference(&p);
    let zero = vec![0.0; full.dim()];
    let g_full = gradient(&full, &zero);
    let g_folded = gradient(&energy, &z);
    let largest = TotalEnergy::max_nodal_force(&g_full);
    let measured = energy.nodal_force_measure(&g_folded);
    // The same forces summed in another order: rounding of a few terms of ~1 N.
    assert!(
        (measured - largest).abs() <= 1e-12 * largest,
        "{measured} against {largest}"
    );
    // The folded energy evaluates one twine of each mirror pair, counted twice: its value is
    // the whole net's, to the rounding of a sum of ~1,000 terms (absolute: loads times
    // displacements of both signs cancel in it).
    // (The total energy I(x): each is referenced at other positions.)
    let v_full = full.value(&zero) + full.value_offset();
    let v_folded = energy.value(&z) + energy.value_offset();
    let size = full.value_offset().abs().max(v_full.abs());
    assert!(
        (v_folded - v_full).abs() <= 1e-12 * size,
        "{v_folded} against {v_full}"
    );
    // Its folded gradient is the fold of the whole net's: the folded unknowns' forces at the
    // nodes they move, summed over each mirror pair.
    let mut g_fold_of_full = vec![Vector3::zeros(); p.len()];
    full.scatter(&g_full, &mut g_fold_of_full);
    let mut expected = vec![0.0; energy.dim()];
    energy.gather(&g_fold_of_full, 1.0, &mut expected);
    for (j, (a, e)) in g_folded.iter().zip(&expected).enumerate() {
        assert!(
            (a - e).abs() <= 1e-12 * largest,
            "folded gradient {j}: {a} against {e}"
        );
    }
    // And the full gradient of a symmetric shape is symmetric (forces mirror images).
    let forces: Vec<Vector3<f64>> = g_full
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect();
    let free = full.free_nodes();
    for (f, &node) in free.iter().enumerate() {
        let image = free.iter().position(|&n| n == mirror.image(node)).unwrap();
        assert!((forces[f] - reflect(&forces[image])).norm() <= 1e-12 * largest);
    }
}

#[test]
fn the_folded_energy_is_the_whole_nets_on_every_net_size() {
    // Every net closes into the cod-end node with two twines from each knot of its last row
    // (twines with the same two ends): the fold must count each of them, on small nets (where
    // they lie on the plane or mirror each other across it) as on large ones.
    for (around, along) in [
        (3, 2),
        (4, 2),
        (5, 3),
        (6, 4),
        (9, 5),
        (16, 8),
        (21, 11),
        (50, 26),
    ] {
        assert_folded_is_whole(around, along, |net| {
            vec![Mirror::of(net).expect("the cod-end on an ellipse is mirror symmetric")]
        });
    }
}

#[test]
fn a_folded_energy_with_knot_bending_keeps_its_bending_hessian() {
    // A scene with knot bending folds its energy where the corners are mirror images
    // (`usable_mirror`): the folded Hessian must then carry the corners' bending as its
    // gradient does.
    let codend = Codend::new(common::small_spec(), ELLIPSE).unwrap();
    let net = &codend.net;
    let bending = KnotBending::new(net, &codend.corners, 0.01).expect("valid corners");
    let mut energy = TotalEnergy::with_bending(net, TwineLaw::paper(), EXACT, bending);
    let stretched: Vec<_> = net
        .nodes
        .iter()
        .map(|p| Vector3::new(1.2 * p.x, p.y, p.z))
        .collect();
    energy.set_reference(&stretched);
    let mirror = Mirror::of(net).expect("the cod-end on an ellipse is mirror symmetric");
    energy.set_mirror(Some(&mirror));
    let mut rng = SmallRng::seed_from_u64(11);
    let z: Vec<f64> = (0..energy.dim())
        .map(|_| rng.gen_range(-1e-3..1e-3))
        .collect();
    let g = gradient(&energy, &z);
    assert_hessian_of_the_gradient(&energy, &z, &g);
}

/// The terms the warm steps' preconditioner corrects for a twine that went slack or taut
/// (`scene/twine_flips.rs`) are the Hessian's own: with the slack regularisation's sideways
/// part off, the Hessian's change from no regularisation to its full scale is the sum over
/// the slack twines of `a_k w_k wᵀ_k`, `a_k` the axial stiffness `hessian_values_and_twine_states` records
/// and `w_k` the twine's direction folded onto the unknowns by `gather_node`, on the whole
/// net and folded; and a taut twine's axial stiffness is the derivative of its tension along
/// its length (central differences of the law).
#[test]
fn the_flipped_twines_rank_one_terms_are_the_hessians_own() {
    let slack = SlackStiffness {
        axial_fraction: 1e-3,
        sideways_fraction: 0.0,
    };
    for folded in [false, true] {
        let (codend, mut energy) = small_codend_energy(ELLIPSE, slack);
        if folded {
            let mirror = Mirror::of(&codend.net).expect("the ellipse is mirror symmetric");
            energy.set_mirror(Some(&mirror));
        }
        let mut rng = SmallRng::seed_from_u64(5);
        let z: Vec<f64> = (0..energy.dim())
            .map(|_| rng.gen_range(-1e-3..1e-3))
            .collect();
        energy.set_slack_scale(1.0);
        let full = dense_hessian(&energy, &z);
        let (mut axial, mut state) = (Vec::new(), Vec::new());
        let mut values = vec![0.0; energy.pattern().row_idx.len()];
        energy.hessian_values_and_twine_states(&z, &mut values, &mut axial, &mut state);
        let mut plain = vec![0.0; values.len()];
        energy.hessian_values(&z, &mut plain);
        assert_eq!(values, plain, "the same Hessian with the states recorded");
        energy.set_slack_scale(0.0);
        let none = dense_hessian(&energy, &z);
        energy.set_slack_scale(1.0);
        let n = energy.dim();
        let mut sum = nalgebra::DMatrix::<f64>::zeros(n, n);
        let (mut slack_twines, mut taut_twines) = (0, 0);
        let mut positions = Vec::new();
        energy.positions(&z, &mut positions);
        for k in 0..state.len() {
            let u = energy.twine_direction(&z, k);
            let (a, b) = energy.twine_ends(k);
            match state[k] {
                0 => {
                    slack_twines += 1;
                    let mut w = vec![0.0; n];
                    energy.gather_node(a, &(-u), &mut w);
                    energy.gather_node(b, &u, &mut w);
                    let w = nalgebra::DVector::from_vec(w);
                    sum += &w * w.transpose() * axial[k];
                }
                1 if !folded => {
                    taut_twines += 1;
                    let l0 = codend.net.twines[k].rest_length;
                    let t = (positions[b] - positions[a]).norm() / l0;
                    let h = 1e-6;
                    let law = energy.law();
                    let fd = (law.tension(t + h) - law.tension(t - h)) / (2.0 * h * l0);
                    // Central differences of a polynomial law: truncation h²·W''''/6 and
                    // rounding ε·T/h, both below 1e-6 of the stiffness.
                    assert!(
                        (axial[k] - fd).abs() <= 1e-6 * fd.abs(),
                        "twine {k} at t = {t}: {} against {fd}",
                        axial[k]
                    );
                }
                _ => {}
            }
        }
        assert!(
            slack_twines > 10,
            "{slack_twines} slack twines: a case with some"
        );
        assert!(
            folded || taut_twines > 10,
            "{taut_twines} taut twines: a case with some"
        );
        let scale = full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let change = &full - &none;
        let g = gradient(&energy, &z);
        for i in 0..n {
            for j in 0..n {
                // The kept diagonal of a plane node's reversed component (its gradient is 0 by
                // construction, no twine's direction reaches it) is the fold's, not a twine's.
                if folded && i == j && g[i] == 0.0 {
                    continue;
                }
                // Sums of a dozen terms of size ≤ `scale`: rounding below 1e-12 of it.
                assert!(
                    (change[(i, j)] - sum[(i, j)]).abs() <= 1e-12 * scale,
                    "folded {folded}, ({i}, {j}): {} against {}",
                    change[(i, j)],
                    sum[(i, j)]
                );
            }
        }
    }
}

fn yawed(degrees: f64, speed: f64) -> Vector3<f64> {
    let yaw = degrees.to_radians();
    Vector3::new(speed * yaw.cos(), speed * yaw.sin(), 0.0)
}

#[test]
fn a_symmetric_scene_solves_the_half_net_to_the_full_nets_equilibrium() {
    let cases = [
        (LoadModel::paper(), 0.0, yawed(0.0, 1.0)),
        (LoadModel::paper(), 0.0, yawed(25.0, 1.2)),
        (LoadModel::morison(), 0.0, yawed(10.0, 1.0)),
        (LoadModel::morison(), 2.0, yawed(5.0, 1.0)),
    ];
    for (loads, blocked, flow) in cases {
        let (half, whole) = reduced_and_whole(loads, blocked, flow);
        assert!(
            half.last_report().mirrored,
            "{loads:?} at {flow:?}: not reduced"
        );
        assert!(!whole.last_report().mirrored);
        for scene in [&half, &whole] {
            assert!(
                scene.outputs().residual <= TIGHT,
                "{loads:?}: {:?}",
                scene.last_report()
            );
        }
        let gap = largest_gap(half.positions(), whole.positions());
        assert!(
            gap <= SAME_EQUILIBRIUM,
            "{loads:?} at {flow:?}: {gap:e} m apart"
        );
        // Warm steps along a turn keep reducing and keep agreeing.
        let (mut half, mut whole) = (half, whole);
        for k in 1..=3 {
            let inputs = Inputs {
                flow: yawed(3.0 * k as f64, 1.0 + 0.05 * k as f64),
                ..half.inputs()
            };
            half.update(inputs).unwrap();
            whole.update(inputs).unwrap();
            assert!(half.last_report().mirrored);
            let gap = largest_gap(half.positions(), whole.positions());
            assert!(
                gap <= SAME_EQUILIBRIUM,
                "{loads:?} step {k}: {gap:e} m apart"
            );
        }
    }
}

#[test]
fn an_input_that_breaks_the_mirror_is_solved_on_the_full_net() {
    let mut rng = SmallRng::seed_from_u64(12);
    let symmetric = yawed(10.0, 1.0);
    // The whole net along the same inputs, never reduced.
    let (mut scene, mut whole) = reduced_and_whole(LoadModel::paper(), 0.0, symmetric);
    assert!(scene.last_report().mirrored);
    for _ in 0..3 {
        // A flow across the plane, of random size and sign.
        let flow = Vector3::new(1.0, rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3));
        let inputs = Inputs {
            flow,
            ..scene.inputs()
        };
        scene.update(inputs).unwrap();
        whole.update(inputs).unwrap();
        assert!(!scene.last_report().mirrored, "reduced at {flow:?}");
        let gap = largest_gap(scene.positions(), whole.positions());
        assert!(
            gap <= SAME_EQUILIBRIUM,
            "at {flow:?}: {gap:e} m from the whole net's"
        );
        // The equilibrium is not symmetric: what the reduction would have lost.
        let mirror = Mirror::of(scene.net()).unwrap();
        assert!(mirror.asymmetry(scene.positions()) > 1e-4);
    }
    // Back to a symmetric flow: reduced again, the same equilibrium as the full net's.
    let inputs = Inputs {
        flow: symmetric,
        ..scene.inputs()
    };
    scene.update(inputs).unwrap();
    whole.update(inputs).unwrap();
    assert!(scene.last_report().mirrored);
    assert!(largest_gap(scene.positions(), whole.positions()) <= SAME_EQUILIBRIUM);
    // An opening that breaks it (every generated shape keeps it): the same net from a file
    // with one opening knot raised 1 cm. The file's net is symmetric otherwise, and reduced.
    let net = Codend::new(common::small_spec(), ELLIPSE).unwrap().net;
    for (raise, reduced) in [(0.0, true), (0.01, false)] {
        let mut file = NetFile::from_net(&net);
        let first = net.fixed.iter().position(|&f| f).unwrap();
        file.nodes[first][2] += raise;
        let scene = Scene::new(
            &SceneConfig {
                net: NetSource::Inline(file),
                ..config(LoadModel::paper(), 0.0, symmetric, Symmetry::Auto)
            },
            None,
        )
        .unwrap();
        assert_eq!(
            scene.last_report().mirrored,
            reduced,
            "opening knot raised {raise} m"
        );
    }
}

#[test]
fn a_warm_step_across_the_plane_from_a_reduced_equilibrium_is_the_whole_nets_step() {
    // Under Morison drag every warm step starts from the tangent prediction, taken at the
    // (symmetric, reduced) equilibrium for a change across the plane; the step itself is then
    // solved on the whole net, and must be the whole net's own step.
    for flow in [
        Vector3::new(1.0, 0.05, 0.02),
        Vector3::new(0.9, -0.1, -0.05),
    ] {
        let start = yawed(5.0, 1.0);
        let (mut half, mut whole) = reduced_and_whole(LoadModel::morison(), 0.0, start);
        let inputs = Inputs {
            flow,
            ..half.inputs()
        };
        half.update(inputs).unwrap();
        whole.update(inputs).unwrap();
        assert!(!half.last_report().mirrored);
        let gap = largest_gap(half.positions(), whole.positions());
        assert!(gap <= SAME_EQUILIBRIUM, "to {flow:?}: {gap:e} m apart");
    }
}

#[test]
fn the_tangent_of_a_reduced_scene_is_the_full_nets_in_every_direction() {
    let flow = yawed(15.0, 1.0);
    let (mut half, mut whole) = reduced_and_whole(LoadModel::paper(), 0.0, flow);
    let directions = [
        Vector3::new(0.1, 0.0, 0.0),
        Vector3::new(0.0, 0.1, 0.0),
        // Across the plane: the reduced scene solves it on the reversed half.
        Vector3::new(0.0, 0.0, 0.1),
    ];
    for d in directions {
        let change = Inputs {
            flow: d,
            opening_a: 0.0,
            opening_b: 0.01,
            blocked_meshes: 0.0,
        };
        let a = half.tangent(&change).unwrap();
        let b = whole.tangent(&change).unwrap();
        let size = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        // Both solved to 1e-12 relative (the tangent's Krylov accuracy) at equilibria ~1e-12 m
        // apart (measured), amplified by the stiff first twines: measured 2e-10 of the largest
        // motion in each direction, flow.z on the reversed half included.
        let gap = largest_gap(&a, &b);
        assert!(
            gap <= 1e-9 * size,
            "direction {d:?}: {gap:e} against {size:e}"
        );
    }
}

/// Knot bending keeps the mirror (every family's corners are mirror images of each other): its
/// scenes are reduced, and reach the whole net's equilibrium, cold and along warm steps, and
/// the tangent across the plane (on the reversed half) is the whole net's. Bending is not
/// convex, so this is a check, not a consequence: from the same symmetric start both solves
/// reach the same symmetric equilibrium.
#[test]
fn a_scene_with_knot_bending_solves_the_half_net_to_the_full_nets_equilibrium() {
    for (mesh, k_b) in [
        (MeshType::Diamond, 1e-3),
        (MeshType::T90 { knot_side: 0.01 }, 1e-5),
        (MeshType::Square, 1e-3),
    ] {
        let solve = |symmetry| {
            let mut c = config(LoadModel::paper(), 0.0, yawed(5.0, 1.0), symmetry);
            c.mesh = mesh;
            c.opening_stiffness = k_b;
            let reach = mesh.max_opening_radius(&common::small_spec());
            c.opening = Opening::Ellipse {
                a: 0.6 * reach,
                b: 0.45 * reach,
            };
            // The bent ellipses take a few hundred Newton iterations (README, Mesh families).
            c.solver.max_iterations = 1000;
            Scene::new(&c, None).unwrap_or_else(|e| panic!("{}: {e}", mesh.name()))
        };
        let (mut half, mut whole) = (solve(Symmetry::Auto), solve(Symmetry::Off));
        let name = mesh.name();
        assert!(half.last_report().mirrored, "{name}: not reduced");
        assert!(!whole.last_report().mirrored);
        let gap = largest_gap(half.positions(), whole.positions());
        assert!(gap <= SAME_EQUILIBRIUM, "{name}: {gap:e} m apart");
        for k in 1..=2 {
            let inputs = Inputs {
                flow: yawed(5.0 + 2.0 * k as f64, 1.0 + 0.05 * k as f64),
                ..half.inputs()
            };
            half.update(inputs).unwrap();
            whole.update(inputs).unwrap();
            assert!(half.last_report().mirrored, "{name} step {k}");
            let gap = largest_gap(half.positions(), whole.positions());
            assert!(gap <= SAME_EQUILIBRIUM, "{name} step {k}: {gap:e} m apart");
        }
        let across = Inputs {
            flow: Vector3::new(0.0, 0.0, 0.1),
            ..Inputs::no_change()
        };
        let (a, b) = (
            half.tangent(&across).unwrap(),
            whole.tangent(&across).unwrap(),
        );
        let size = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        // As in the tangent test above: both to 1e-12 relative at equilibria ~1e-9 m apart.
        let gap = largest_gap(&a, &b);
        assert!(
            gap <= 1e-9 * size,
            "{name} across the plane: {gap:e} against {size:e}"
        );
    }
}
