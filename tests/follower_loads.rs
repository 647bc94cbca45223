//! Loads that follow the net (issue 6): Morison drag on every twine and the catch pressure.
//! Checked by what the solver cannot fake: the load Jacobian against finite differences, the
//! global balance, axisymmetry, the membrane result `p π r²` at the catch front, the U² law on
//! a frozen shape, the response to the opening and the flow direction, refinement, and the
//! agreement of the two independent equilibrium methods (Newton–Krylov and the fixed point).

mod common;

use codend::model::{LoadModel, TwineLaw};
use codend::net::{CodendSpec, Opening};
use codend::scene::{
    CatchSettings, FollowerMethod, Inputs, NetSource, Scene, SceneConfig, SolverSettings,
};
use nalgebra::Vector3;

/// 20 meshes around, 10 along, 0.1 m mesh side (reach ≈ 0.64 m): 401 knots.
fn spec() -> CodendSpec {
    CodendSpec {
        meshes_around: 20,
        meshes_along: 10,
        mesh_side: 0.1,
    }
}

fn config(opening: Opening, loads: LoadModel, blocked_meshes: f64) -> SceneConfig {
    SceneConfig {
        net: NetSource::Codend(spec()),
        opening,
        loads,
        catch: CatchSettings {
            blocked_meshes,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn circle() -> Opening {
    Opening::Ellipse { a: 0.4, b: 0.4 }
}

/// Loads of no flow model at all: only the catch pressure acts.
fn no_flow_loads() -> LoadModel {
    LoadModel::Paper {
        drag_per_knot: 0.0,
        lift_per_knot: 0.0,
        reference_speed: 1.0,
    }
}

fn solved(config: &SceneConfig) -> Scene {
    let scene = Scene::new(config, None).expect("the scene solves");
    assert!(scene.last_report().converged);
    scene
}

/// Deterministic per-node direction, for Jacobian checks.
fn direction(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            Vector3::new((t * 0.37).sin(), (t * 1.13).cos(), (t * 2.71).sin())
        })
        .collect()
}

#[test]
fn load_jacobian_matches_central_differences_morison_and_catch() {
    let mut scene = solved(&config(circle(), LoadModel::morison(), 3.5));
    let yawed = Inputs {
        flow: Vector3::new(1.2, 0.4, -0.3),
        ..scene.inputs()
    };
    // An equilibrium shape, moved off axisymmetry so that no symmetry hides an error.
    let positions: Vec<Vector3<f64>> = scene
        .positions()
        .iter()
        .enumerate()
        .map(|(i, p)| p + Vector3::new((i as f64).sin(), (i as f64 * 0.5).cos(), 0.0) * 0.01)
        .collect();
    // Fixed knots do not move: their loads are reactions and the Jacobian has no columns there.
    let v: Vec<Vector3<f64>> = direction(positions.len())
        .into_iter()
        .zip(&scene.net().fixed)
        .map(|(d, &fixed)| if fixed { Vector3::zeros() } else { d })
        .collect();
    let jv = scene.load_jacobian_product(&positions, &yawed, &v).unwrap();
    let h = 1e-6;
    let at = |scene: &mut Scene, s: f64| {
        let x: Vec<Vector3<f64>> = positions.iter().zip(&v).map(|(p, d)| p + d * s).collect();
        scene.loads_at(&x, &yawed).unwrap()
    };
    let (plus, minus) = (at(&mut scene, h), at(&mut scene, -h));
    let fixed = &scene.net().fixed;
    let mut largest: f64 = 0.0;
    for i in 0..positions.len() {
        let fd = (plus[i] - minus[i]) / (2.0 * h);
        if fixed[i] {
            assert_eq!(jv[i], Vector3::zeros(), "fixed knot {i} is a reaction");
            continue;
        }
        largest = largest.max(fd.norm());
        // Central differences of ~1 N loads: O(h²) truncation plus 1e-16 N / 1e-6 m rounding.
        assert!((jv[i] - fd).norm() < 1e-6, "knot {i}: {} vs {fd}", jv[i]);
    }
    assert!(
        largest > 1.0,
        "the check must see a real Jacobian, largest {largest}"
    );
}

/// The Krylov products apply the twines' Morison blocks computed once per linearisation
/// (`LoadModel::twine_jacobians`): the same sums of the same products as computing them in
/// every product, so the solvers' iterates are unchanged bit for bit.
#[test]
fn kept_twine_blocks_give_the_jacobian_product_bit_for_bit() {
    let scene = solved(&config(circle(), LoadModel::morison(), 0.0));
    let flow = Vector3::new(1.2, 0.4, -0.3);
    let positions = scene.positions().to_vec();
    let v = direction(positions.len());
    let model = LoadModel::morison();
    let mut fresh = vec![Vector3::zeros(); positions.len()];
    model.add_jacobian_product(scene.net(), &positions, flow, &v, &mut fresh);
    let mut blocks = Vec::new();
    model.twine_jacobians(scene.net(), &positions, flow, &mut blocks);
    assert_eq!(blocks.len(), scene.net().twines.len());
    let mut kept = vec![Vector3::zeros(); positions.len()];
    LoadModel::add_linearised_product(scene.net(), &blocks, &v, &mut kept);
    assert!(fresh.iter().any(|f| f.norm() > 1.0), "a real Jacobian");
    assert_eq!(kept, fresh);
    // Dead loads have no blocks and no product.
    LoadModel::paper().twine_jacobians(scene.net(), &positions, flow, &mut blocks);
    assert!(blocks.is_empty());
}

#[test]
fn frozen_shape_drag_scales_as_the_speed_squared() {
    let mut scene = solved(&config(circle(), LoadModel::morison(), 4.0));
    let positions = scene.positions().to_vec();
    let base = scene.inputs();
    let total = |scene: &mut Scene, speed: f64| -> Vector3<f64> {
        let inputs = Inputs {
            flow: Vector3::new(speed, 0.3 * speed, 0.0),
            ..base
        };
        scene.loads_at(&positions, &inputs).unwrap().iter().sum()
    };
    let (one, three) = (total(&mut scene, 1.0), total(&mut scene, 3.0));
    // Morison and the catch pressure are both homogeneous of degree 2 in U: rounding only.
    assert!(
        (three - one * 9.0).norm() < 1e-9 * three.norm(),
        "{one} {three}"
    );
}

#[test]
fn morison_and_catch_equilibria_balance_and_stay_axisymmetric() {
    let tolerance = SolverSettings::default().tolerance;
    for (loads, blocked) in [
        (LoadModel::morison(), 0.0),
        (LoadModel::morison(), 3.0),
        (LoadModel::paper(), 2.5),
    ] {
        let scene = solved(&config(circle(), loads, blocked));
        let o = scene.outputs();
        let free = scene.net().free_count() as f64;
        // Balance: each free knot is in equilibrium to the tolerance, so the sums differ by at
        // most (free knots) × tolerance.
        let imbalance = (o.opening_force - o.applied_load).norm();
        assert!(
            imbalance <= free * tolerance,
            "{loads:?} {blocked}: {imbalance}"
        );
        assert!(o.residual <= tolerance);
        // Axisymmetry: every knot of a row at one x and one radius (circle, axial flow).
        let n = spec().meshes_around;
        for r in 1..spec().rows() {
            let row = &scene.positions()[r * n..(r + 1) * n];
            let radius = |p: &Vector3<f64>| p.y.hypot(p.z);
            for p in row {
                // The residual 1e-6 N over the sideways stiffness (~T/L ~ 10 N/m): ~1e-7 m.
                assert!((p.x - row[0].x).abs() < 1e-6, "{loads:?} row {r}");
                assert!(
                    (radius(p) - radius(&row[0])).abs() < 1e-6,
                    "{loads:?} row {r}"
                );
            }
        }
        if blocked > 0.0 {
            assert!(o.catch_front_radius > 0.0 && o.catch_front_radius < 0.4);
        } else {
            assert_eq!(o.catch_front_radius, 0.0);
        }
    }
}

#[test]
fn axial_force_through_the_catch_front_is_the_pressure_times_its_area() {
    let blocked = 4.0;
    let scene = solved(&config(circle(), no_flow_loads(), blocked));
    let n = spec().meshes_around;
    let front = spec().rows() - 2 * blocked as usize;
    let positions = scene.positions();
    let law = scene.law().clone();
    // Axial force carried by the twines from row front−1 into row front.
    let carried: f64 = scene
        .net()
        .twines
        .iter()
        .filter(|t| t.a / n == front - 1 && t.b / n == front)
        .map(|t| {
            let d = positions[t.b] - positions[t.a];
            law.tension(d.norm() / t.rest_length) * d.x / d.norm()
        })
        .sum();
    let pressure = CatchSettings::default().pressure(1.0);
    let row = &positions[front * n..(front + 1) * n];
    let polygon: f64 = (0..n)
        .map(|c| {
            let (p, q) = (row[c], row[(c + 1) % n]);
            0.5 * (p.y * q.z - p.z * q.y)
        })
        .sum::<f64>()
        .abs();
    // Discretely exact: the loads behind the cut are p times the front polygon's area; the
    // knots behind it are in equilibrium to the tolerance (N·(2M − front) knots × 1e-6 N).
    let knots = (n * (spec().rows() - front) + 1) as f64;
    assert!(
        (carried - pressure * polygon).abs() <= knots * 1e-6,
        "{carried} vs {}",
        pressure * polygon
    );
    // O'Neill's membrane result p π r², r the front's radius: the polygon of N knots on a
    // circle has sin(2π/N)/(2π/N) of the circle's area (0.984 at N = 20).
    let r = scene.outputs().catch_front_radius;
    let ratio = carried / (pressure * std::f64::consts::PI * r * r);
    let polygon_factor =
        (2.0 * std::f64::consts::PI / n as f64).sin() / (2.0 * std::f64::consts::PI / n as f64);
    assert!(
        (ratio - polygon_factor).abs() < 1e-6,
        "{ratio} vs {polygon_factor}"
    );
    // And the drag output includes the catch: here it is all of it.
    assert!((scene.outputs().opening_force.x - carried).abs() < 1e-3);
}

#[test]
fn drag_follows_the_opening_and_the_flow_direction() {
    let small = solved(&config(
        Opening::Ellipse { a: 0.3, b: 0.3 },
        LoadModel::morison(),
        0.0,
    ));
    let wide = solved(&config(circle(), LoadModel::morison(), 0.0));
    let (d_small, d_wide) = (
        small.outputs().opening_force.x,
        wide.outputs().opening_force.x,
    );
    // Wider opening: meshes open more, twines turn across the flow, more normal drag.
    assert!(d_wide > 1.05 * d_small, "{d_wide} vs {d_small}");
    // The paper's dead loads give the same drag whatever the opening (the issue's complaint).
    let paper_small = solved(&config(
        Opening::Ellipse { a: 0.3, b: 0.3 },
        LoadModel::paper(),
        0.0,
    ));
    let paper_wide = solved(&config(circle(), LoadModel::paper(), 0.0));
    let dead = paper_small.outputs().opening_force - paper_wide.outputs().opening_force;
    assert!(dead.norm() < 1e-6, "{dead}");
    // Yawed flow (1.1°: larger yaws converge slowly under Morison, see the README): the drag
    // turns with it, towards the flow's side, by the order of the yaw (tan 1.1° = 0.02).
    let mut yawed = wide;
    let inputs = Inputs {
        flow: Vector3::new(1.0, 0.02, 0.0),
        ..yawed.inputs()
    };
    yawed.update(inputs).expect("yawed step");
    let f = yawed.outputs().opening_force;
    assert!(f.y > 0.01 * f.x && f.y < 0.1 * f.x, "{f}");
}

#[test]
fn the_corrector_newton_krylov_and_the_fixed_point_reach_the_same_equilibrium() {
    let opening = Opening::Ellipse { a: 0.4, b: 0.25 };
    let mut a = config(opening, LoadModel::morison(), 3.0);
    a.solver.tolerance = 1e-9;
    let mut b = a.clone();
    let mut c = a.clone();
    b.solver.follower_method = FollowerMethod::Picard;
    a.solver.follower_method = FollowerMethod::NewtonKrylov;
    c.solver.follower_method = FollowerMethod::Corrector;
    let (a, b, c) = (solved(&a), solved(&b), solved(&c));
    let gap = |p: &Scene, q: &Scene| common::largest_gap(p.positions(), q.positions());
    // All stop at 1e-9 N; with sideways stiffness ≳ 1 N/m the positions agree to ~1e-9 m.
    // 1e-6 m leaves room for the softest (barely taut) knots.
    assert!(gap(&a, &b) < 1e-6, "{}", gap(&a, &b));
    assert!(gap(&c, &b) < 1e-6, "{}", gap(&c, &b));
    for s in [&a, &b, &c] {
        assert!(s.last_report().load_updates > 0);
    }
}

#[test]
fn morison_cod_end_converges_under_refinement() {
    // N·l0 and M·l0 fixed; twine diameter, law and the sector of flow per twine scale with l0
    // so that the netting (solidity D/l0, stiffness per width) is the same material.
    let positions: Vec<f64> = [(10, 5), (20, 10), (40, 20)]
        .iter()
        .map(|&(around, along)| {
            let l0 = 2.0 / around as f64;
            let scale = l0 / 0.1;
            let config = SceneConfig {
                net: NetSource::Codend(CodendSpec {
                    meshes_around: around,
                    meshes_along: along,
                    mesh_side: l0,
                }),
                opening: circle(),
                law: TwineLaw {
                    k: TwineLaw::paper().k.iter().map(|k| k * scale).collect(),
                },
                loads: LoadModel::Morison {
                    water_density: 1025.0,
                    twine_diameter: 0.004 * scale,
                    normal_coefficient: 1.2,
                    tangential_coefficient: 0.1,
                },
                ..Default::default()
            };
            solved(&config).outputs().codend.x
        })
        .collect();
    let (d1, d2) = (
        (positions[1] - positions[0]).abs(),
        (positions[2] - positions[1]).abs(),
    );
    // First order or better: the change halves (or more) when the mesh is halved.
    assert!(d2 < 0.6 * d1, "{positions:?}");
}

#[test]
fn bad_catch_input_is_refused_and_the_scene_kept() {
    let mut scene = solved(&config(circle(), LoadModel::morison(), 2.0));
    let before = scene.state().clone();
    for blocked in [-1.0, f64::NAN, 10.5] {
        let inputs = Inputs {
            blocked_meshes: blocked,
            ..scene.inputs()
        };
        let e = scene.update(inputs).unwrap_err();
        assert!(e.to_string().contains("blocked meshes"), "{e}");
        assert_eq!(scene.state(), &before);
    }
    let file_net = SceneConfig {
        net: NetSource::Inline(
            serde_json::from_str(
                r#"{"nodes": [[0,0,0],[0.1,0,0]], "twines": [[0,1,0.09]], "fixed": [0]}"#,
            )
            .unwrap(),
        ),
        catch: CatchSettings {
            blocked_meshes: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let e = Scene::new(&file_net, None)
        .err()
        .expect("a catch needs a cod-end");
    assert!(e.to_string().contains("generated cod-end"), "{e}");
}

#[test]
fn warm_steps_under_morison_and_catch_match_cold_solves() {
    let mut warm = solved(&config(
        Opening::Ellipse { a: 0.4, b: 0.3 },
        LoadModel::morison(),
        2.0,
    ));
    for (speed, blocked) in [(1.1, 2.0), (1.1, 3.0), (0.9, 3.5)] {
        let inputs = Inputs {
            flow: Vector3::new(speed, 0.0, 0.0),
            blocked_meshes: blocked,
            ..warm.inputs()
        };
        warm.update(inputs).expect("warm step");
        let mut cold_config = config(
            Opening::Ellipse { a: 0.4, b: 0.3 },
            LoadModel::morison(),
            blocked,
        );
        cold_config.flow = [speed, 0.0, 0.0];
        let cold = solved(&cold_config);
        let gap = (warm.outputs().codend - cold.outputs().codend).norm();
        // Both at 1e-6 N: the cod-end node, held by ~2N twines along the axis, agrees to µm.
        assert!(gap < 1e-5, "{speed} {blocked}: {gap}");
    }
}

/// A solve that says it converged reports a true residual (recomputed from absolute positions)
/// within the tolerance. On `morison-ellipse` the corrector's own measure (in displacements)
/// met 1e-6 N while the true residual was 1.0004e-6 N, and the report said converged.
#[test]
fn a_converged_follower_solve_reports_a_residual_within_the_tolerance() {
    let config = SceneConfig::builtin("morison-ellipse").expect("a built-in scene");
    let scene = solved(&config);
    let report = scene.last_report();
    assert!(
        report.residual <= config.solver.tolerance,
        "reported converged at {} N over the tolerance {} N",
        report.residual,
        config.solver.tolerance
    );
    // And that residual is the scene's own, recomputed from the knots' positions.
    assert_eq!(scene.outputs().residual, report.residual);
}
