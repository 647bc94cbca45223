//! The mesh families of the generator (diamond, T90, square): each family's topology against
//! its documented convention (counts, degrees, the closing, the rotation and the mirror), the
//! cyclic sector problem against the whole net's energy, axisymmetry of the circle from an
//! asymmetric start, force balance, refinement, and the mesh-opening stiffness keeping the
//! catch front open.

mod common;

use codend::model::{CyclicSector, KnotBending, LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, MeshType, Opening};
use codend::scene::{CatchSettings, ColdStart, NetSource, Scene, SceneConfig};
use common::{gradient, largest_gap, positions_of, run_newton};
use nalgebra::{Rotation3, Vector3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::f64::consts::PI;

const T90: MeshType = MeshType::T90 { knot_side: 0.01 };
const FAMILIES: [MeshType; 3] = [MeshType::Diamond, T90, MeshType::Square];

fn spec(n: usize, m: usize, l0: f64) -> CodendSpec {
    CodendSpec {
        meshes_around: n,
        meshes_along: m,
        mesh_side: l0,
    }
}

/// Twines as a multiset of unordered end pairs.
fn twine_set(codend: &Codend, map: impl Fn(usize) -> usize) -> BTreeMap<(usize, usize), usize> {
    let mut set = BTreeMap::new();
    for t in &codend.net.twines {
        let (a, b) = (map(t.a), map(t.b));
        *set.entry((a.min(b), a.max(b))).or_insert(0) += 1;
    }
    set
}

#[test]
fn each_family_has_its_documented_counts_degrees_and_closing() {
    let (n, m) = (7, 4);
    for mesh in FAMILIES {
        let codend = Codend::with_mesh(spec(n, m, 0.1), mesh, Opening::Ellipse { a: 0.1, b: 0.1 })
            .expect("builds");
        let net = &codend.net;
        // The README's totals: nodes, twines, knot rows, knots per row.
        let (nodes, twines, rows, per_row) = match mesh {
            MeshType::Diamond => (2 * m * n + 1, 4 * m * n, 2 * m, n),
            MeshType::T90 { .. } => (4 * m * n + 1, 6 * m * n, 2 * m, 2 * n),
            MeshType::Square => (m * n + 1, 2 * m * n, m, n),
        };
        assert_eq!(net.nodes.len(), nodes, "{}", mesh.name());
        assert_eq!(net.twines.len(), twines, "{}", mesh.name());
        assert_eq!(
            (codend.knot_rows(), codend.knots_per_row()),
            (rows, per_row)
        );
        assert_eq!(codend.codend_node, nodes - 1);
        // Row 0 fixed on the opening, nothing else.
        for (i, &fixed) in net.fixed.iter().enumerate() {
            assert_eq!(fixed, i < per_row, "{}: node {i}", mesh.name());
        }
        let mut degree = vec![0usize; nodes];
        for t in &net.twines {
            degree[t.a] += 1;
            degree[t.b] += 1;
            // Every twine runs from a row to the next (the cod-end node after the last) or
            // lies in one row (square's around twines, T90's knot bars).
            let (ra, rb) = (codend.row(t.a), codend.row(t.b));
            assert!(
                rb == ra || rb == ra + 1,
                "{}: twine rows {ra}→{rb}",
                mesh.name()
            );
        }
        // Degrees: (row 0, inner rows, last row, cod-end node).
        let expected = match mesh {
            MeshType::Diamond => (2, 4, 4, 2 * n),
            MeshType::T90 { .. } => (2, 3, 3, 2 * n),
            MeshType::Square => (3, 4, 4, n),
        };
        for i in 0..nodes - 1 {
            let r = codend.row(i);
            let want = if r == 0 {
                expected.0
            } else if r + 1 < rows {
                expected.1
            } else {
                expected.2
            };
            assert_eq!(
                degree[i],
                want,
                "{}: degree of node {i} (row {r})",
                mesh.name()
            );
        }
        assert_eq!(
            degree[nodes - 1],
            expected.3,
            "{}: cod-end node",
            mesh.name()
        );
        // The closing: the cod-end node is joined to the last row only, every knot of it.
        for t in net.twines.iter().filter(|t| t.b == codend.codend_node) {
            assert_eq!(codend.row(t.a), rows - 1);
        }
        // Mesh corners: one list per knot, none at the cod-end node.
        let corners = match mesh {
            MeshType::Diamond => n + 4 * n * (rows - 2) + 3 * n,
            MeshType::T90 { .. } => 2 * n + 6 * n * (rows - 1),
            MeshType::Square => 2 * n + 4 * n * (rows - 1),
        };
        assert_eq!(codend.corners.len(), corners, "{}", mesh.name());
        assert!(codend.corners.iter().all(|c| c.knot != codend.codend_node));
    }
}

#[test]
fn each_family_is_invariant_under_the_column_rotation_and_the_mirror() {
    let n = 8;
    for mesh in FAMILIES {
        let codend =
            Codend::with_mesh(spec(n, 3, 0.1), mesh, Opening::Ellipse { a: 0.1, b: 0.1 }).unwrap();
        let q = mesh.knots_per_column();
        let per_row = codend.knots_per_row();
        let last = codend.codend_node;
        // Rotation by one mesh column: same row, next column.
        let rotate = |i: usize| {
            if i == last {
                i
            } else {
                (i / per_row) * per_row + (i % per_row + q) % per_row
            }
        };
        assert_eq!(
            twine_set(&codend, rotate),
            twine_set(&codend, |i| i),
            "{}",
            mesh.name()
        );
        for i in 0..last {
            let turn = codend.angle[rotate(i)] - codend.angle[i] - 1.0 / n as f64;
            assert!(
                (turn - turn.round()).abs() < 1e-12,
                "{}: node {i}",
                mesh.name()
            );
        }
        // Mirror u → −u: each knot has an image in its row at the opposite angle.
        let mirror = |i: usize| {
            if i == last {
                return i;
            }
            let row = codend.row_knots(codend.row(i));
            row.clone()
                .find(|&j| {
                    let d = codend.angle[j] + codend.angle[i];
                    (d - d.round()).abs() < 1e-12
                })
                .unwrap_or_else(|| panic!("{}: node {i} has no mirror image", mesh.name()))
        };
        assert_eq!(
            twine_set(&codend, mirror),
            twine_set(&codend, |i| i),
            "{}",
            mesh.name()
        );
    }
}

#[test]
fn the_sector_energy_is_the_nets_per_column_on_symmetric_shapes() {
    // model::CyclicSector against TotalEnergy on the whole net: value / N, gradient of a
    // column-0 knot (with bending and loads).
    let mut rng = SmallRng::seed_from_u64(5);
    for mesh in FAMILIES {
        let n = 6;
        let codend =
            Codend::with_mesh(spec(n, 3, 0.1), mesh, Opening::Ellipse { a: 0.09, b: 0.09 })
                .unwrap();
        let k_b = 0.02;
        let mut sector = CyclicSector::new(
            &codend,
            0.09,
            TwineLaw::paper(),
            SlackStiffness::default(),
            k_b,
        );
        let mut z = sector.unknowns_of(&codend.net.nodes, codend.codend_node);
        z.iter_mut().for_each(|v| *v += rng.gen_range(-0.01..0.01));
        let positions = sector.expand(&codend, &z);
        let load = Vector3::new(0.03, 0.0, 0.016);
        let per_node: Vec<Vector3<f64>> = (0..positions.len())
            .map(|i| {
                let phi = 2.0 * PI * codend.angle[i];
                Rotation3::from_axis_angle(&Vector3::x_axis(), phi) * load
            })
            .collect();
        sector.set_loads_from(&codend, &per_node);
        let bending = KnotBending::new(&codend.net, &codend.corners, k_b).unwrap();
        let mut full = TotalEnergy::with_bending(
            &codend.net,
            TwineLaw::paper(),
            SlackStiffness::default(),
            bending,
        );
        full.set_reference(&positions);
        let mut loads = per_node.clone();
        loads[codend.codend_node] = Vector3::new(0.2, 0.0, 0.0);
        sector.set_loads_from(&codend, &loads);
        full.set_loads(&loads);
        let zero = vec![0.0; full.dim()];
        let whole = full.value(&zero) + full.value_offset();
        let mut g = vec![0.0; sector.dim()];
        let per_sector = sector.value_gradient(&z, &mut g);
        // Sums of ~100 terms of ~1 J in two orders: rounding.
        assert!(
            (per_sector * n as f64 - whole).abs() <= 1e-9 * whole.abs().max(1.0),
            "{}: {per_sector} × {n} vs {whole}",
            mesh.name()
        );
        let g_full = gradient(&full, &zero);
        let q = mesh.knots_per_column();
        let per_row = codend.knots_per_row();
        let column_0: Vec<usize> = (per_row..codend.codend_node)
            .filter(|i| (i % per_row) < q)
            .collect();
        for (k, &node) in column_0.iter().enumerate() {
            let f = full.unknown_of(node).unwrap();
            for j in 0..3 {
                // Gradients of ~1e3 N: rounding.
                assert!(
                    (g[3 * k + j] - g_full[3 * f + j]).abs() <= 1e-8,
                    "{}: node {node}",
                    mesh.name()
                );
            }
        }
        let f = full.unknown_of(codend.codend_node).unwrap();
        // The cod-end node's axial force is the sum of N columns' shares: rounding.
        assert!((g[g.len() - 1] * n as f64 - g_full[3 * f]).abs() <= 1e-8);
    }
}

/// Largest distance of a knot from the rotation of its column-0 image (and of the cod-end
/// node from the axis), m.
fn asymmetry(codend: &Codend, x: &[Vector3<f64>]) -> f64 {
    let n = codend.spec.meshes_around;
    let q = codend.mesh.knots_per_column();
    let per_row = codend.knots_per_row();
    let mut worst = x[codend.codend_node].y.hypot(x[codend.codend_node].z);
    for i in per_row..codend.codend_node {
        let c = codend.column(i);
        let image = (i / per_row) * per_row + (i % per_row) % q;
        let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), 2.0 * PI * c as f64 / n as f64);
        worst = worst.max((x[i] - turn * x[image]).norm());
    }
    worst
}

#[test]
fn the_circle_under_axial_flow_is_axisymmetric_from_an_asymmetric_start() {
    for mesh in FAMILIES {
        let s = spec(8, 4, 0.05);
        let r = 0.75 * mesh.max_opening_radius(&s);
        let codend = Codend::with_mesh(s, mesh, Opening::Ellipse { a: r, b: r }).unwrap();
        let energy = common::codend_energy(
            &codend,
            &LoadModel::paper(),
            Vector3::x(),
            SlackStiffness::default(),
        );
        let mut rng = SmallRng::seed_from_u64(8);
        let mut z: Vec<f64> = (0..energy.dim())
            .map(|_| rng.gen_range(-0.004..0.004))
            .collect();
        // Above the residual's rounding floor (16 ε · k1/l0 · extent ≈ 4e-11 N on this 0.2 m
        // net, the scene's own floor): a tolerance below it is met or not by rounding luck.
        let (report, _) = run_newton(&energy, &mut z, 1e-10, 500);
        assert!(
            report.termination.converged(),
            "{}: {report:?}",
            mesh.name()
        );
        let x = positions_of(&energy, &z);
        let spread = asymmetry(&codend, &x);
        // The figure. Newton's last steps are quadratic: at a 1e-10 N residual the
        // point is ~1e-10 m from the (unique, symmetric) minimiser per N/m of stiffness.
        assert!(spread <= 1e-9, "{}: asymmetry {spread:e} m", mesh.name());
    }
}

/// A scene of `mesh` on `spec` with a circular opening of 75 % of the family's reach.
fn scene_config(mesh: MeshType, spec: CodendSpec, loads: LoadModel, blocked: f64) -> SceneConfig {
    let radius = 0.75 * mesh.max_opening_radius(&spec);
    let mut config = SceneConfig {
        net: NetSource::Codend(spec),
        mesh,
        opening: Opening::Ellipse {
            a: radius,
            b: radius,
        },
        loads,
        catch: CatchSettings {
            blocked_meshes: blocked,
            ..Default::default()
        },
        ..Default::default()
    };
    config.solver.tolerance = 1e-9;
    config
}

fn check_balance(scene: &Scene, what: &str) {
    let o = scene.outputs();
    let gap = (o.opening_force - o.applied_load).norm();
    // Exactly Σ_free g_i = F_opening − F_applied: at most n_free × residual.
    let bound = scene.net().free_count() as f64 * o.residual;
    assert!(
        gap <= bound.max(1e-12),
        "{what}: gap {gap:e} N, bound {bound:e} N"
    );
    // The solves stop at 1e-9 N a knot: over a few hundred knots far below a millionth of loads
    // of newtons.
    assert!(gap <= 1e-6 * o.applied_load.norm(), "{what}: gap {gap:e} N");
}

#[test]
fn the_opening_force_balances_the_load_in_every_family() {
    for mesh in FAMILIES {
        let s = spec(16, 8, 0.05);
        for (what, loads, blocked, k_b) in [
            ("paper loads", LoadModel::paper(), 0.0, 0.0),
            (
                "Morison and 3 meshes of catch",
                LoadModel::morison(),
                3.0,
                0.0,
            ),
            ("with opening stiffness", LoadModel::morison(), 3.0, 1e-3),
        ] {
            let mut config = scene_config(mesh, s, loads, blocked);
            config.opening_stiffness = k_b;
            let scene =
                Scene::new(&config, None).unwrap_or_else(|e| panic!("{} {what}: {e}", mesh.name()));
            check_balance(&scene, &format!("{} {what}", mesh.name()));
        }
        // And an ellipse, where the guess is not the answer and Newton does the work.
        let mut config = scene_config(mesh, s, LoadModel::paper(), 0.0);
        config.opening = config
            .opening
            .with_size(config.opening.size().0, 0.6 * config.opening.size().1);
        config.solver.max_iterations = 2000;
        let scene =
            Scene::new(&config, None).unwrap_or_else(|e| panic!("{} ellipse: {e}", mesh.name()));
        check_balance(&scene, &format!("{} ellipse", mesh.name()));
    }
}

/// The same physical net at refinement `f`: N·f around, M·f along, l0/f (T90's knot side
/// too), twine stiffness k/f, the same total drag and lift spread over the free knots.
fn refined(mesh: MeshType, f: usize) -> SceneConfig {
    let mesh = match mesh {
        MeshType::T90 { knot_side } => MeshType::T90 {
            knot_side: knot_side / f as f64,
        },
        other => other,
    };
    let s = spec(16 * f, 8 * f, 0.05 / f as f64);
    // One opening for all levels: 75 % of the coarsest net's reach (the reach hardly changes).
    let radius = 0.75 * mesh.max_opening_radius(&spec(16, 8, 0.05));
    let opening = Opening::Ellipse {
        a: radius,
        b: radius,
    };
    let codend = Codend::with_mesh(s, mesh, opening).unwrap();
    let free = codend.net.free_count() as f64;
    let mut config = scene_config(
        mesh,
        s,
        LoadModel::Paper {
            drag_per_knot: 7.0 / free,
            lift_per_knot: 4.0 / free,
            reference_speed: 1.0,
        },
        0.0,
    );
    config.opening = opening;
    config.law = TwineLaw {
        k: TwineLaw::paper().k.iter().map(|k| k / f as f64).collect(),
    };
    config
}

#[test]
fn every_family_converges_under_refinement() {
    for mesh in FAMILIES {
        let x: Vec<f64> = [1, 2, 4]
            .iter()
            .map(|&f| {
                let scene = Scene::new(&refined(mesh, f), None).expect("solves");
                scene.outputs().codend.x
            })
            .collect();
        let (d1, d2) = ((x[1] - x[0]).abs(), (x[2] - x[1]).abs());
        let order = (d1 / d2).log2();
        eprintln!(
            "{}: cod-end x at f = 1, 2, 4: {x:?}; order {order:.2}",
            mesh.name()
        );
        // Lumped knot loads and the point closure are O(l0): differences shrink about 2× per
        // halving (as the diamond's test in physics.rs), and the finest is under a mesh side.
        assert!((0.5..=2.5).contains(&order), "{}: {x:?}", mesh.name());
        assert!(d2 <= 0.05 / 2.0, "{}: {x:?}", mesh.name());
    }
}

#[test]
fn opening_stiffness_keeps_the_meshes_at_the_catch_front_open() {
    for mesh in FAMILIES {
        let angle = |k_b: f64| {
            let mut config = scene_config(mesh, spec(16, 8, 0.05), LoadModel::morison(), 3.0);
            config.opening_stiffness = k_b;
            let scene = Scene::new(&config, None).expect("solves");
            (scene.catch_front_opening_angle(), scene.profile())
        };
        let (free, profile) = angle(0.0);
        let (stiff, _) = angle(2e-3);
        eprintln!(
            "{}: catch-front opening {:.2}° without, {:.2}° with k_b = 2e-3 N·m/rad",
            mesh.name(),
            free.to_degrees(),
            stiff.to_degrees()
        );
        assert_eq!(profile.len(), mesh.rows(&spec(16, 8, 0.05)));
        // The rest angle is 90°: the stiffness pulls every mesh towards it.
        assert!(
            (stiff - PI / 2.0).abs() < (free - PI / 2.0).abs(),
            "{}: {free} → {stiff}",
            mesh.name()
        );
    }
}

#[test]
fn every_family_tends_to_its_stiffness_free_equilibrium_as_k_b_vanishes() {
    for mesh in FAMILIES {
        let solved = |k_b: f64| {
            let mut config = scene_config(mesh, spec(16, 8, 0.05), LoadModel::paper(), 0.0);
            config.opening_stiffness = k_b;
            config.solver.tolerance = 1e-10;
            let scene = Scene::new(&config, None)
                .unwrap_or_else(|e| panic!("{} k_b = {k_b}: {e}", mesh.name()));
            scene.positions().to_vec()
        };
        let free = solved(0.0);
        let offsets: Vec<f64> = [1e-5, 1e-6, 1e-7]
            .iter()
            .map(|&k| largest_gap(&solved(k), &free))
            .collect();
        eprintln!(
            "{}: largest knot offset from k_b = 0 at k_b = 1e-5, 1e-6, 1e-7: {offsets:?}",
            mesh.name()
        );
        // The shape depends smoothly on k_b near 0 (linear at a regular equilibrium, a factor
        // 10 a decade); at least 3 a decade leaves room for the next order and for slack twines.
        for pair in offsets.windows(2) {
            assert!(pair[0] > 3.0 * pair[1], "{}: {offsets:?}", mesh.name());
        }
        // The smallest stiffness moves no knot by more than a tenth of a millimetre.
        assert!(offsets[2] < 1e-4, "{}: {offsets:?}", mesh.name());
    }
}

/// A cold T90 or square net on an ellipse goes through the equilibrium on the circle of radius
/// √(ab) and the tangent prediction from there (`scene/cold.rs`): it reaches the equilibrium
/// the direct solve from the guess on the ellipse reaches, within the default iteration cap
/// (the direct T90 solve needed 256). Nets with knot bending are not routed (another branch).
#[test]
fn t90_and_square_on_an_ellipse_solve_cold_through_the_circle_to_the_same_equilibrium() {
    for (mesh, a, b) in [(T90, 0.4, 0.3), (MeshType::Square, 0.3, 0.25)] {
        let mut config = scene_config(mesh, spec(20, 10, 0.1), LoadModel::paper(), 0.0);
        config.opening = Opening::Ellipse { a, b };
        let mut direct = config.clone();
        direct.solver.cold_start = ColdStart::Direct;
        direct.solver.max_iterations = 1000;
        let routed = Scene::new(&config, None).expect("converges within the default cap");
        let report = routed.last_report();
        assert!(report.converged && report.residual <= 1e-9, "{report:?}");
        // The circle's solve and the warm step to the ellipse.
        assert_eq!(report.substeps, 2, "{}: {report:?}", mesh.name());
        let reference = Scene::new(&direct, None).expect("the direct solve converges");
        assert_eq!(reference.last_report().substeps, 1);
        // Dead loads on a convex energy (each W((t − 1)+) is convex and non-decreasing in a
        // convex twine length): one equilibrium. Both stop at 1e-9 N a knot; over the softest
        // sideways stiffness of these nets (twine tension over mesh side, ≳ 0.1 N/m) that is
        // ≲ 1e-8 m (measured 3e-13 and 5e-10 m).
        let gap = largest_gap(routed.positions(), reference.positions());
        assert!(gap <= 1e-8, "{}: largest knot gap {gap:e} m", mesh.name());
    }
    // Not routed: the diamond with knot bending, whose energy is not convex (through the
    // circle it reached another equilibrium, 0.1 m away and of higher energy).
    let mut c = scene_config(
        MeshType::Diamond,
        spec(20, 10, 0.1),
        LoadModel::paper(),
        0.0,
    );
    c.opening = Opening::Ellipse { a: 0.4, b: 0.3 };
    c.opening_stiffness = 0.01;
    c.solver.max_iterations = 1000;
    let scene = Scene::new(&c, None).expect("the direct solve converges");
    assert_eq!(scene.last_report().substeps, 1);
}

/// The circle under axial Morison drag is its sector guess's equilibrium in every family, also
/// where the square net's hoops are all slack (its opening at 75 % of its reach): the sector is
/// solved from the shrunk cone under the per-knot estimate of the drag, then on its own shape.
/// Before, the square sector started from the diamond's radii under the drag on that shape, did
/// not converge, and the full solve paid for it (this 50×52 net: 47 iterations, 1.0 s; at a
/// 0.6 m opening it failed after 404 iterations with 0.23 N left).
/// Not T90 on this long net: its sector stops short (slack bars near the cod-end node) and the
/// full solve does the rest (measured with `codend solve`: 112 iterations, 3.4 s; 260 before).
#[test]
fn the_circle_under_morison_drag_starts_at_its_equilibrium_in_diamond_and_square_nets() {
    for mesh in [MeshType::Diamond, MeshType::Square] {
        let mut config = scene_config(mesh, spec(50, 52, 0.1), LoadModel::morison(), 0.0);
        // The default tolerance: the sector stops at 1e-9 N (its own rule), the full net's
        // residual then sums a row of such errors on a knot.
        config.solver.tolerance = 1e-6;
        let scene = Scene::new(&config, None).unwrap_or_else(|e| panic!("{}: {e}", mesh.name()));
        let report = scene.last_report();
        assert!(report.converged, "{}: {report:?}", mesh.name());
        assert_eq!(report.iterations, 0, "{}: {report:?}", mesh.name());
        check_balance(&scene, mesh.name());
    }
}
