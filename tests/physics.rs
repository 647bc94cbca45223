//! Physical invariants of equilibria: the opening force balances the applied load (four paper
//! scenes, per-twine drag), the circle is axisymmetric and the ellipse mirror-symmetric, a
//! twine and a chain have the stretch of the law (solved by hand here), the paper equilibria
//! agree with an independent solver, and the net converges under refinement.
//!
//! Error bounds come from the residual: near the minimiser the energy is strongly convex with
//! modulus μ = λ_min(Hessian), so a point with gradient g is within |g|₂/μ of the exact
//! equilibrium. For the paper net μ is estimated by inverse iteration with the library's sparse
//! Cholesky; a further Newton step from the equilibrium estimates the actual error.
//!
//! Helpers: the solved scenes, their error estimates and the force-balance checks
//! (`physics/solved.rs`), the symmetry checks (`physics/symmetry.rs`), and the twines and
//! chains solved by hand (`physics/chains.rs`).

#[path = "physics/chains.rs"]
mod chains;
mod common;
#[path = "physics/solved.rs"]
mod solved;
#[path = "physics/symmetry.rs"]
mod symmetry;

use chains::{chain, check_chain, laws};
use codend::model::{LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{CodendSpec, Net, NetFile, Opening, Twine};
use codend::scene::{NetSource, Scene, SceneConfig};
use common::{
    gradient, hand_stiffness, json_vector, norm, positions_of, run_newton, stretch_by_bisection,
};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use solved::{
    check_force_balance, check_paper_applied_load, paper, solve, EXACT, PAPER_TOL,
    REFERENCE_RESIDUAL,
};
use symmetry::{check_rows_axisymmetric, mirror};

#[test]
fn opening_force_balances_the_load_paper_circle() {
    let s = paper("paper-circle");
    check_paper_applied_load(s, "paper-circle");
    check_force_balance(s, "paper-circle");
}

#[test]
fn opening_force_balances_the_load_paper_ellipse() {
    let s = paper("paper-ellipse");
    check_paper_applied_load(s, "paper-ellipse");
    check_force_balance(s, "paper-ellipse");
}

#[test]
fn opening_force_balances_the_load_paper_square() {
    let s = paper("paper-square");
    check_paper_applied_load(s, "paper-square");
    check_force_balance(s, "paper-square");
}

#[test]
fn opening_force_balances_the_load_paper_four_knots() {
    let s = paper("paper-four-knots");
    // Only four knots are fixed: the other 96 opening knots are free and loaded too.
    assert_eq!(s.free_count(), 10_401 - 4);
    check_paper_applied_load(s, "paper-four-knots");
    check_force_balance(s, "paper-four-knots");
}

#[test]
fn opening_force_balances_per_twine_drag() {
    let mut config = SceneConfig::builtin("paper-circle").expect("built-in");
    config.loads = LoadModel::twine_drag();
    config.solver.tolerance = PAPER_TOL;
    let s = solve(&config);
    // (3.2) by hand: F = ½ f ρ Cd d l0 |U| U per twine, half to each free end; the lift
    // cancels over the circle.
    let per_twine = 0.5 * 0.08 * 1025.0 * 1.8 * 0.004 * 0.05;
    let net = s.net();
    let free_ends: usize = net
        .twines
        .iter()
        .map(|t| (!net.fixed[t.a]) as usize + (!net.fixed[t.b]) as usize)
        .sum();
    let expected = Vector3::new(0.5 * per_twine * free_ends as f64, 0.0, 0.0);
    // Sums of ~4e4 terms of ~7e-3 N: rounding ≲ 1e-12 N.
    assert!(
        (s.outputs.applied_load - expected).norm() <= 1e-9,
        "applied {:?} vs (3.2) {expected:?}",
        s.outputs.applied_load
    );
    check_force_balance(&s, "paper-circle with per-twine drag");
}

#[test]
fn paper_circle_is_axisymmetric() {
    let s = paper("paper-circle");
    // The exact minimiser is unique (all twines taut: strictly convex) and the problem is
    // invariant under the N-fold rotation and the mirrors, so it is axisymmetric. Our point is
    // within one Newton step of it (quadratic convergence), checked to be < 1e-10 m; 1e-9 m,
    // the figure, is then ten times the error: only a symmetry bug can exceed it.
    assert_eq!(s.slack_count(), 0);
    let (_, _, newton_step) = s.error_estimate();
    assert!(
        newton_step < 1e-10,
        "equilibrium error estimate {newton_step:e} m"
    );
    check_rows_axisymmetric(&s.codend, &s.positions, 1e-9, "paper-circle");
    let cod = s.outputs.codend;
    assert!(
        cod.y.abs() <= 1e-9 && cod.z.abs() <= 1e-9,
        "cod-end {cod:?}"
    );
}

#[test]
fn small_circle_from_an_asymmetric_start_is_axisymmetric() {
    // Start from a randomly perturbed cone (no symmetry left) and solve with Newton: the
    // result is within |g|₂/μ of the unique, axisymmetric minimiser.
    let (codend, energy) = common::small_codend_energy(
        Opening::Ellipse { a: 0.12, b: 0.12 },
        SlackStiffness::default(),
    );
    let mut rng = SmallRng::seed_from_u64(42);
    let mut z: Vec<f64> = (0..energy.dim())
        .map(|_| rng.gen_range(-0.005..0.005))
        .collect();
    let (report, _) = run_newton(&energy, &mut z, 1e-10, 300);
    assert!(report.termination.converged(), "{report:?}");
    let x = positions_of(&energy, &z);
    let mut exact = TotalEnergy::new(&codend.net, TwineLaw::paper(), EXACT);
    exact.set_reference(&x);
    let zero = vec![0.0; energy.dim()];
    let mu = common::smallest_eigenvalue(&common::dense_hessian(&exact, &zero));
    assert!(mu > 0.0, "λ_min = {mu}");
    // Distance to the symmetric minimiser ≤ |g|₂/μ (μ/2 as the margin for the Hessian's change
    // over that distance); two knots of a row can differ by twice that.
    let bound = 2.0 * 2.0 * norm(&gradient(&energy, &z)) / mu;
    check_rows_axisymmetric(&codend, &x, bound.max(1e-13), "small circle");
}

#[test]
fn paper_ellipse_is_mirror_symmetric() {
    let s = paper("paper-ellipse");
    assert_eq!(s.codend.spec.meshes_around % 2, 0);
    assert_eq!(s.slack_count(), 0);
    // Same argument as for the circle: unique minimiser, invariant under both mirrors; our
    // point is within one Newton step (< 1e-10 m) of it, so 1e-9 m is ten times the error.
    let (_, _, newton_step) = s.error_estimate();
    assert!(
        newton_step < 1e-10,
        "equilibrium error estimate {newton_step:e} m"
    );
    for (flip_y, what) in [(false, "z → −z"), (true, "y → −y")] {
        for (i, p) in s.positions.iter().enumerate() {
            let q = s.positions[mirror(&s.codend, i, flip_y)];
            let image = if flip_y {
                Vector3::new(p.x, -p.y, p.z)
            } else {
                Vector3::new(p.x, p.y, -p.z)
            };
            assert!(
                (q - image).norm() <= 1e-9,
                "{what}: node {i} at {p:?}, its mirror at {q:?}"
            );
        }
    }
    let cod = s.outputs.codend;
    assert!(
        cod.y.abs() <= 1e-9 && cod.z.abs() <= 1e-9,
        "cod-end {cod:?}"
    );
}

#[test]
fn circle_initial_configuration_is_already_its_equilibrium() {
    // src/scene/initial.rs: the axisymmetric sector solution is "exact for a circular opening
    // under axial flow", solved to 1e-9 N "so that the circle's full solve starts at its
    // answer". Its mapping onto the full net should keep that residual (10× margin for the
    // mapping's rounding).
    for config in [
        common::small_scene_config(Opening::Ellipse { a: 0.12, b: 0.12 }),
        SceneConfig::builtin("paper-circle").expect("built-in"),
    ] {
        let scene = Scene::unsolved(&config, None).expect("builds");
        let r = scene.outputs().residual;
        assert!(
            r <= 1e-8,
            "{:?}: initial residual {r:e} N; the sector solution is not the circle's equilibrium",
            config.net
        );
    }
}

#[test]
fn single_twine_has_the_stretch_of_the_law() {
    let mut rng = SmallRng::seed_from_u64(7);
    for k in laws() {
        for force in [0.01, 0.3, 2.0, 50.0, 300.0] {
            let dir = Vector3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
            .normalize();
            let l0 = rng.gen_range(0.01..0.2);
            let origin = Vector3::new(rng.gen_range(-1.0..1.0), 0.3, -0.2);
            let net = Net::new(
                vec![origin, origin + dir * (1.001 * l0)],
                vec![Twine {
                    a: 0,
                    b: 1,
                    rest_length: l0,
                }],
                vec![true, false],
                None,
            )
            .expect("one twine");
            let mut energy =
                TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
            energy.set_loads(&[Vector3::zeros(), dir * force]);
            let tol = 1e-10 * (1.0 + force);
            let mut z = vec![0.0; 3];
            let (report, _) = run_newton(&energy, &mut z, tol, 200);
            assert!(
                report.termination.converged(),
                "{k:?}, {force} N: {report:?}"
            );
            let x = positions_of(&energy, &z);
            let t = (x[1] - x[0]).norm() / l0;
            let expected = stretch_by_bisection(&k, force);
            // Residual r in the tension gives |δt| ≤ r / W''(t); plus rounding of L/l0.
            let allowed = 2.0 * tol / hand_stiffness(&k, expected) + 8.0 * f64::EPSILON;
            assert!(
                (t - expected).abs() <= allowed,
                "law {k:?}, {force} N: stretch {t}, by hand {expected} (±{allowed:e})"
            );
            // The twine stays along the load: sideways stiffness T/L resists any drift.
            let side = ((x[1] - x[0]) - dir * (x[1] - x[0]).dot(&dir)).norm();
            // Plus rounding of ~1 m coordinates (a few ulps).
            assert!(
                side <= tol / (force / (t * l0)) + 1e-14,
                "sideways {side:e} m"
            );
        }
    }
}

#[test]
fn chain_under_an_end_load_has_one_stretch() {
    let mut rng = SmallRng::seed_from_u64(8);
    for k in laws() {
        let dir = Vector3::new(0.3, -0.5, 0.8).normalize();
        let mut loads = vec![0.0; 9];
        loads[8] = 4.0;
        let net = chain(dir, &loads, &mut rng);
        let mut energy =
            TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
        energy.set_loads(net.loads.as_ref().unwrap());
        let tol = 1e-10;
        let mut z = vec![0.0; energy.dim()];
        let (report, _) = run_newton(&energy, &mut z, tol, 200);
        assert!(report.termination.converged(), "{report:?}");
        check_chain(
            &net,
            &positions_of(&energy, &z),
            &k,
            &loads,
            tol,
            "end-loaded chain",
        );
    }
}

#[test]
fn chain_with_loads_on_every_knot_carries_the_loads_beyond() {
    let mut rng = SmallRng::seed_from_u64(9);
    for k in laws() {
        let dir = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), 1.0).normalize();
        let loads: Vec<f64> = (0..12).map(|_| rng.gen_range(0.1..5.0)).collect();
        let net = chain(dir, &loads, &mut rng);
        // Directly on the energy…
        let mut energy =
            TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
        energy.set_loads(net.loads.as_ref().unwrap());
        let tol = 1e-10;
        let mut z = vec![0.0; energy.dim()];
        let (report, _) = run_newton(&energy, &mut z, tol, 200);
        assert!(report.termination.converged(), "{report:?}");
        check_chain(
            &net,
            &positions_of(&energy, &z),
            &k,
            &loads,
            tol,
            "loaded chain",
        );

        // …and through a scene with the chain as an inline net file, no flow.
        let config = SceneConfig {
            net: NetSource::Inline(NetFile::from_net(&net)),
            law: TwineLaw { k: k.clone() },
            flow: [0.0, 0.0, 0.0],
            solver: codend::scene::SolverSettings {
                tolerance: tol,
                ..Default::default()
            },
            ..Default::default()
        };
        let scene = Scene::new(&config, None).expect("chain scene solves");
        check_chain(
            &net,
            scene.positions(),
            &k,
            &loads,
            tol,
            "loaded chain scene",
        );
        let o = scene.outputs();
        let total: f64 = loads.iter().sum();
        let expected_stretch = stretch_by_bisection(&k, total);
        let allowed =
            loads.len() as f64 * tol / hand_stiffness(&k, expected_stretch) + 8.0 * f64::EPSILON;
        assert!((o.max_stretch - expected_stretch).abs() <= allowed, "{o:?}");
        // Tension of the first twine = all loads, up to the residuals of the knots beyond.
        assert!(
            (o.max_tension - total).abs() <= loads.len() as f64 * tol + 1e-12,
            "{o:?}"
        );
        assert!(
            (o.applied_load - dir * total).norm() <= 1e-12 * total,
            "{o:?}"
        );
        assert!(
            (o.opening_force - dir * total).norm() <= loads.len() as f64 * tol + 1e-12,
            "{o:?}"
        );
        assert_eq!(o.slack_twines, 0);
    }
}

#[test]
fn paper_equilibria_agree_with_the_independent_reference() {
    let Some(reference) = common::reference_scenes() else {
        return;
    };
    for name in ["paper-circle", "paper-ellipse"] {
        let r = &reference[name];
        let s = paper(name);
        let o = &s.outputs;
        assert_eq!(
            r["nodes"].as_u64(),
            Some(s.net().nodes.len() as u64),
            "{name}"
        );
        assert_eq!(
            r["twines"].as_u64(),
            Some(s.net().twines.len() as u64),
            "{name}"
        );
        assert_eq!(
            r["free_nodes"].as_u64(),
            Some(s.free_count() as u64),
            "{name}"
        );
        assert_eq!(
            r["slack_twines"].as_u64(),
            Some(o.slack_twines as u64),
            "{name}"
        );

        // Position error bounds: ours |g|₂/μ; the reference's residual < 2e-10 N per node
        // gives |g|₂ ≤ √n_free · 2e-10 N. μ from inverse iteration, halved as a margin for its
        // convergence and for the Hessian's change between the two points.
        let (g2, mu, _) = s.error_estimate();
        assert!(mu > 0.0);
        let nf = s.free_count() as f64;
        let position_tol = 2.0 * (g2 + nf.sqrt() * REFERENCE_RESIDUAL) / mu;
        let codend = json_vector(&r["codend"]);
        eprintln!(
            "{name}: |g|₂ = {g2:e} N, μ = {mu:e} N/m, position tol {position_tol:e} m, \
             cod-end gap {:e} m",
            (o.codend - codend).norm()
        );
        assert!(
            (o.codend - codend).norm() <= position_tol,
            "{name}: cod-end {:?} vs reference {codend:?} (tol {position_tol:e} m)",
            o.codend
        );
        // A twine's length moves by at most twice the largest node move.
        let l0 = s.codend.spec.mesh_side;
        let stretch_tol = 2.0 * position_tol / l0;
        let max_stretch = r["max_stretch"].as_f64().unwrap();
        assert!(
            (o.max_stretch - max_stretch).abs() <= stretch_tol,
            "{name}: max stretch {} vs reference {max_stretch} (tol {stretch_tol:e})",
            o.max_stretch
        );
        let tension_tol = hand_stiffness(&s.law.k, o.max_stretch) * stretch_tol;
        let max_tension = r["max_tension"].as_f64().unwrap();
        assert!(
            (o.max_tension - max_tension).abs() <= tension_tol,
            "{name}: max tension {} vs reference {max_tension} (tol {tension_tol:e} N)",
            o.max_tension
        );
        // Both opening forces equal their applied loads within n_free · residual.
        let force = json_vector(&r["opening_force"]);
        let force_tol = nf * (o.residual + REFERENCE_RESIDUAL) + 1e-9;
        assert!(
            (o.opening_force - force).norm() <= force_tol,
            "{name}: opening force {:?} vs reference {force:?} (tol {force_tol:e} N)",
            o.opening_force
        );
    }
}

/// The same physical net at refinement level `f`: meshes 2× finer per level (N·f around,
/// M·f along, l0/f), so the same circumference and length of netting; twine stiffness k/f
/// (f times more twines share a cut, each carrying 1/f of the membrane tension at the same
/// strain); the same total drag and lift spread over the free knots.
fn refined(f: usize) -> SceneConfig {
    let spec = CodendSpec {
        meshes_around: 16 * f,
        meshes_along: 8 * f,
        mesh_side: 0.05 / f as f64,
    };
    let free_knots = ((2 * spec.meshes_along - 1) * spec.meshes_around + 1) as f64;
    let (total_drag, total_lift) = (7.0, 4.0);
    let mut config = SceneConfig {
        net: NetSource::Codend(spec),
        opening: Opening::Ellipse { a: 0.12, b: 0.12 },
        law: TwineLaw {
            k: TwineLaw::paper().k.iter().map(|k| k / f as f64).collect(),
        },
        loads: LoadModel::Paper {
            drag_per_knot: total_drag / free_knots,
            lift_per_knot: total_lift / free_knots,
            reference_speed: 1.0,
        },
        ..Default::default()
    };
    config.solver.tolerance = 1e-9;
    config
}

#[test]
fn codend_position_converges_under_refinement() {
    let x: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&f| solve(&refined(f)).outputs.codend.x)
        .collect();
    let (d1, d2) = ((x[1] - x[0]).abs(), (x[2] - x[1]).abs());
    // Lumped knot loads and the point closure at the cod-end node are O(l0) effects: the
    // differences should shrink by ~2 per halving. Observed order log2(d1/d2) in [0.5, 2].
    let order = (d1 / d2).log2();
    eprintln!("cod-end x at N = 16, 32, 64: {x:?}; order {order:.2}");
    assert!(
        (0.5..=2.0).contains(&order),
        "cod-end x {x:?}: differences {d1:e}, {d2:e}, order {order}"
    );
    // And the finest change is below one (finest-but-one) mesh side: an O(l0) error with a
    // constant of order one.
    assert!(d2 <= 0.05 / 2.0, "cod-end x {x:?}");
}
