//! The mesh-opening stiffness (`model::KnotBending`, `TotalEnergy::with_bending`): its gradient
//! and Hessian against central differences on random shapes of every mesh family, its
//! invariance under rigid motions, zero energy and force at the rest angles, the pattern it adds
//! (and does not add at k_b = 0), and the equilibrium tending to the stiffness-free one as
//! k_b → 0.

mod common;

use codend::model::{KnotBending, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, Corner, MeshType, Opening};
use codend::scene::{NetSource, Scene, SceneConfig};
use common::{dense_hessian, gradient};
use nalgebra::{DMatrix, Rotation3, Vector3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

/// No slack regularisation: the Hessians compared with differences are the exact ones.
const EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

/// Mesh-opening stiffness of the derivative tests, N·m/rad: large enough that bending is not
/// rounding beside the twines.
const K_B: f64 = 0.05;

fn families() -> [MeshType; 3] {
    [
        MeshType::Diamond,
        MeshType::T90 { knot_side: 0.03 },
        MeshType::Square,
    ]
}

/// A small cod-end of each family (6 meshes around, 3 along, 10 cm meshes; the square net
/// reaches a radius of 0.1 m).
fn small(mesh: MeshType) -> Codend {
    let spec = CodendSpec {
        meshes_around: 6,
        meshes_along: 3,
        mesh_side: 0.1,
    };
    Codend::with_mesh(spec, mesh, Opening::Ellipse { a: 0.09, b: 0.08 }).expect("small net")
}

/// A twine law a billion times weaker than the paper's: with it the energy is the bending's
/// to 1e-9, so differences of it are not swamped by the rounding of the twines' energy.
fn weak_law() -> TwineLaw {
    TwineLaw::linear(1e-9 * TwineLaw::paper().k[0])
}

/// The net's cone with every free knot moved at random by up to 30 % of a mesh side: generic
/// corners (no right angles; straight ones have probability zero).
fn random_shape(codend: &Codend, rng: &mut SmallRng) -> Vec<Vector3<f64>> {
    codend
        .net
        .nodes
        .iter()
        .zip(&codend.net.fixed)
        .map(|(p, &fixed)| {
            if fixed {
                *p
            } else {
                p + Vector3::from_fn(|_, _| rng.gen_range(-0.03..0.03))
            }
        })
        .collect()
}

/// The energies under `law` with and without bending, referenced at `shape`.
fn energies(codend: &Codend, shape: &[Vector3<f64>], law: TwineLaw) -> (TotalEnergy, TotalEnergy) {
    let bending = KnotBending::new(&codend.net, &codend.corners, K_B).expect("valid corners");
    let mut with = TotalEnergy::with_bending(&codend.net, law.clone(), EXACT, bending);
    let mut without = TotalEnergy::new(&codend.net, law, EXACT);
    with.set_reference(shape);
    without.set_reference(shape);
    (with, without)
}

/// The bending part of the gradient: with minus without (the twine loops are the same code on
/// the same numbers, so the twines cancel to rounding).
fn bending_gradient(with: &TotalEnergy, without: &TotalEnergy, z: &[f64]) -> Vec<f64> {
    gradient(with, z)
        .iter()
        .zip(gradient(without, z))
        .map(|(a, b)| a - b)
        .collect()
}

#[test]
fn bending_gradient_matches_central_differences_on_random_shapes() {
    let mut rng = SmallRng::seed_from_u64(14);
    for mesh in families() {
        let codend = small(mesh);
        for _ in 0..3 {
            let shape = random_shape(&codend, &mut rng);
            let (with, without) = energies(&codend, &shape, weak_law());
            let z: Vec<f64> = (0..with.dim())
                .map(|_| rng.gen_range(-1e-3..1e-3))
                .collect();
            let g = bending_gradient(&with, &without, &z);
            let h = 1e-7;
            let mut zp = z.clone();
            let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for j in 0..z.len() {
                zp[j] = z[j] + h;
                let plus = with.value(&zp) - without.value(&zp);
                zp[j] = z[j] - h;
                let minus = with.value(&zp) - without.value(&zp);
                zp[j] = z[j];
                let fd = (plus - minus) / (2.0 * h);
                // Central differences: h² E''' ~ 1e-14 · k_b/l³ ≤ 1e-8 N for arms down to
                // l ~ 5 mm (distorted T90 knot bars) and the rounding ε·E/h ~ 1e-10 N of the
                // bending energy (E ~ 0.1 J): 1e-7 of the largest entry.
                assert!(
                    (fd - g[j]).abs() <= 1e-7 * scale.max(1.0),
                    "{}: ∂E/∂z[{j}] = {} but differences give {fd}",
                    mesh.name(),
                    g[j]
                );
            }
            assert!(
                scale > 1e-3,
                "{}: bending gradient {scale} is too small to test",
                mesh.name()
            );
        }
    }
}

#[test]
fn bending_hessian_matches_central_differences_of_the_gradient() {
    let mut rng = SmallRng::seed_from_u64(90);
    for mesh in families() {
        let codend = small(mesh);
        for _ in 0..2 {
            let shape = random_shape(&codend, &mut rng);
            let (with, without) = energies(&codend, &shape, weak_law());
            let n = with.dim();
            let z = vec![0.0; n];
            let exact = dense_hessian(&with, &z) - dense_hessian(&without, &z);
            let h = 1e-6;
            let mut fd = DMatrix::zeros(n, n);
            let mut zp = z.clone();
            for j in 0..n {
                zp[j] = h;
                let plus = bending_gradient(&with, &without, &zp);
                zp[j] = -h;
                let minus = bending_gradient(&with, &without, &zp);
                zp[j] = 0.0;
                for i in 0..n {
                    fd[(i, j)] = (plus[i] - minus[i]) / (2.0 * h);
                }
            }
            let scale = exact.abs().max();
            let error = (&exact - &fd).abs().max();
            // h² g''' ~ 1e-12 · k_b/l0⁴ ~ 1e-9 N/m plus the gradient's rounding
            // ε·|g|/h ~ 1e-16 · 1 N / 1e-6: 1e-6 of the largest entry (~10 N/m).
            assert!(
                error <= 1e-6 * scale.max(1.0),
                "{}: Hessian off by {error:e} (largest entry {scale:e})",
                mesh.name()
            );
            assert!(
                scale > 1.0,
                "{}: bending Hessian {scale} too small to test",
                mesh.name()
            );
        }
    }
}

#[test]
fn the_absolute_position_gradient_is_the_energys() {
    // KnotBending::add_gradient (the outputs' and the residual's) against TotalEnergy's.
    let mut rng = SmallRng::seed_from_u64(7);
    for mesh in families() {
        let codend = small(mesh);
        let shape = random_shape(&codend, &mut rng);
        let (with, without) = energies(&codend, &shape, TwineLaw::paper());
        let g = bending_gradient(&with, &without, &vec![0.0; with.dim()]);
        let bending = KnotBending::new(&codend.net, &codend.corners, K_B).unwrap();
        let mut per_node = vec![Vector3::zeros(); shape.len()];
        bending.add_gradient(&codend.net, &shape, &mut per_node);
        for (f, &node) in with.free_nodes().iter().enumerate() {
            let expected = Vector3::new(g[3 * f], g[3 * f + 1], g[3 * f + 2]);
            // The same terms; `expected` is a difference of gradients with the paper's twines
            // (up to ~1e4 N): their rounding, ε · 1e4 N, is the tolerance's scale.
            assert!(
                (per_node[node] - expected).norm() <= 1e-10,
                "{}: node {node}",
                mesh.name()
            );
        }
        let energy = with.value(&vec![0.0; with.dim()]) - without.value(&vec![0.0; with.dim()]);
        // A difference of total energies of ~1e3 J: their rounding.
        assert!((bending.energy(&codend.net, &shape) - energy).abs() <= 1e-10);
    }
}

#[test]
fn bending_is_invariant_under_rigid_motions() {
    let mut rng = SmallRng::seed_from_u64(3);
    for mesh in families() {
        let codend = small(mesh);
        let shape = random_shape(&codend, &mut rng);
        let bending = KnotBending::new(&codend.net, &codend.corners, K_B).unwrap();
        let rotation = Rotation3::from_euler_angles(0.7, -1.9, 2.4);
        let shift = Vector3::new(3.0, -1.0, 0.5);
        let moved: Vec<Vector3<f64>> = shape.iter().map(|p| rotation * p + shift).collect();
        let (e0, e1) = (
            bending.energy(&codend.net, &shape),
            bending.energy(&codend.net, &moved),
        );
        // Angles from rotated vectors: rounding of a few operations on O(1) numbers.
        assert!(
            (e0 - e1).abs() <= 1e-12 * e0.max(1.0),
            "{}: {e0} vs {e1}",
            mesh.name()
        );
        assert!(e0 > 0.0);
        let (mut g0, mut g1) = (
            vec![Vector3::zeros(); shape.len()],
            vec![Vector3::zeros(); shape.len()],
        );
        bending.add_gradient(&codend.net, &shape, &mut g0);
        bending.add_gradient(&codend.net, &moved, &mut g1);
        let mut sum = Vector3::zeros();
        for (a, b) in g0.iter().zip(&g1) {
            assert!(
                (rotation * a - b).norm() <= 1e-10 * (1.0 + a.norm()),
                "{}",
                mesh.name()
            );
            sum += a;
        }
        // Internal forces: no net force on the whole net.
        assert!(sum.norm() <= 1e-10, "{}: net force {sum}", mesh.name());
    }
}

/// The corners at knot `knot`, in the order the generator lists them (cyclic around it).
fn corners_at(codend: &Codend, knot: usize) -> Vec<Corner> {
    codend
        .corners
        .iter()
        .filter(|c| c.knot == knot)
        .copied()
        .collect()
}

#[test]
fn bending_is_zero_at_the_rest_angles() {
    for mesh in families() {
        let codend = small(mesh);
        // An interior knot: row 2, column 1 (first end of the column for T90).
        let knot = 2 * codend.knots_per_row() + mesh.knots_per_column();
        let corners = corners_at(&codend, knot);
        assert!(corners.len() >= 3, "{}", mesh.name());
        // Consecutive corners share a twine, and around the knot they close the turn: in
        // unloaded netting the rest angles sum to 2π.
        for (j, c) in corners.iter().enumerate() {
            let next = corners[(j + 1) % corners.len()];
            assert_eq!(
                c.twines[1],
                next.twines[0],
                "{}: corners out of order",
                mesh.name()
            );
        }
        let turn: f64 = corners.iter().map(|c| c.rest_angle).sum();
        assert!((turn - 2.0 * PI).abs() < 1e-12, "{}: {turn}", mesh.name());
        // Lay the knot's twines in a plane at the rest angles, each at its own length.
        let mut positions = codend.net.nodes.clone();
        positions[knot] = Vector3::new(1.0, 2.0, 3.0);
        let mut direction: f64 = 0.3;
        for c in &corners {
            let twine = codend.net.twines[c.twines[0]];
            let end = if twine.a == knot { twine.b } else { twine.a };
            let length = 0.05 + 0.01 * end as f64 / positions.len() as f64;
            positions[end] = positions[knot]
                + Vector3::new(
                    direction.cos(),
                    0.6 * direction.sin(),
                    0.8 * direction.sin(),
                ) * length;
            direction += c.rest_angle;
        }
        let bending = KnotBending::new(&codend.net, &corners, K_B).unwrap();
        let energy = bending.energy(&codend.net, &positions);
        let mut g = vec![Vector3::zeros(); positions.len()];
        bending.add_gradient(&codend.net, &positions, &mut g);
        let largest = g.iter().map(|v| v.norm()).fold(0.0, f64::max);
        // Angles recomputed from rounded coordinates: θ − θ0 ~ 1e-15.
        assert!(
            energy <= 1e-28,
            "{}: energy {energy:e} at rest",
            mesh.name()
        );
        assert!(
            largest <= 1e-12,
            "{}: force {largest:e} at rest",
            mesh.name()
        );
    }
}

#[test]
fn the_pattern_grows_only_with_stiffness() {
    for mesh in families() {
        let codend = small(mesh);
        let plain = TotalEnergy::new(&codend.net, TwineLaw::paper(), EXACT);
        let off = KnotBending::new(&codend.net, &codend.corners, 0.0).unwrap();
        let zero = TotalEnergy::with_bending(&codend.net, TwineLaw::paper(), EXACT, off);
        assert_eq!(plain.pattern(), zero.pattern(), "{}", mesh.name());
        assert!(zero.bending().is_none());
        let on = KnotBending::new(&codend.net, &codend.corners, K_B).unwrap();
        let stiff = TotalEnergy::with_bending(&codend.net, TwineLaw::paper(), EXACT, on);
        assert!(
            stiff.pattern().row_idx.len() > plain.pattern().row_idx.len(),
            "{}: corners couple the far ends of their twines",
            mesh.name()
        );
    }
    let codend = small(MeshType::Diamond);
    assert!(KnotBending::new(&codend.net, &codend.corners, -1.0).is_err());
    assert!(KnotBending::new(&codend.net, &codend.corners, f64::NAN).is_err());
}

/// The small diamond scene of `common` with stiffness `k_b`, solved tightly.
fn solved_with(k_b: f64) -> Scene {
    let mut config = SceneConfig {
        net: NetSource::Codend(common::small_spec()),
        opening: Opening::Ellipse { a: 0.12, b: 0.12 },
        opening_stiffness: k_b,
        ..Default::default()
    };
    config.solver.tolerance = 1e-10;
    Scene::new(&config, None).unwrap_or_else(|e| panic!("k_b = {k_b}: {e}"))
}

#[test]
fn the_equilibrium_tends_to_the_stiffness_free_one_as_k_b_vanishes() {
    let free = solved_with(0.0).outputs().codend;
    let offsets: Vec<f64> = [1e-6, 1e-7, 1e-8]
        .iter()
        .map(|&k| (solved_with(k).outputs().codend - free).norm())
        .collect();
    eprintln!("cod-end offset from k_b = 0 at k_b = 1e-6, 1e-7, 1e-8: {offsets:?}");
    // The shape depends smoothly on k_b at a regular (all-taut) equilibrium: the offset is
    // linear in k_b, a factor 10 per decade (within 30 %: the next order).
    for pair in offsets.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((7.0..=13.0).contains(&ratio), "offsets {offsets:?}");
    }
    // Each solve is within |g|/μ ~ 1e-10 N / (1 N/m) of its equilibrium: far below the offsets.
    assert!(
        offsets[2] > 1e-8 && offsets[2] < 1e-5,
        "offsets {offsets:?}"
    );
}

/// The corners of every family are mirror images of each other in z = 0 (what lets a scene
/// with knot bending be solved on the half net), and a node map that is not a symmetry of the
/// corners is told apart: two knots of different rows swapped.
#[test]
fn the_corners_are_mapped_onto_corners_by_the_mirror_and_by_nothing_else() {
    for mesh in families() {
        let spec = CodendSpec {
            meshes_around: 8,
            meshes_along: 4,
            mesh_side: 0.05,
        };
        let r = 0.6 * mesh.max_opening_radius(&spec);
        let codend = Codend::with_mesh(spec, mesh, Opening::Ellipse { a: r, b: 0.7 * r }).unwrap();
        let bending = KnotBending::new(&codend.net, &codend.corners, 1e-3).unwrap();
        let mirror = codend::net::Mirror::of(&codend.net).expect("mirror symmetric");
        assert!(bending.is_mapped_by(|i| mirror.image(i)), "{}", mesh.name());
        assert!(bending.is_mapped_by(|i| i), "{}: the identity", mesh.name());
        let (a, b) = (codend.knots_per_row() + 1, 2 * codend.knots_per_row() + 3);
        let swapped = |i: usize| {
            if i == a {
                b
            } else if i == b {
                a
            } else {
                i
            }
        };
        assert!(!bending.is_mapped_by(swapped), "{}: a swap", mesh.name());
    }
}

/// A twine whose chord shrinks below half its rest length carries no bending (README, *Mesh
/// families*): on a T90 net whose first knot bar is collapsed to 1e-10 of its length, the
/// bending force on its ends stays of the order of k_b over a mesh side, where with the
/// unweighted angle it would be k_b over the bar's length, 1e10 times more.
#[test]
fn a_twine_that_shrinks_to_nothing_takes_its_corners_bending_with_it() {
    let codend = small(MeshType::T90 { knot_side: 0.01 });
    let mut rng = SmallRng::seed_from_u64(3);
    let mut shape = random_shape(&codend, &mut rng);
    // The first free knot bar (T90 ids: bar (r, c) has ends 2(rN + c) and 2(rN + c) + 1).
    let n = codend.spec.meshes_around;
    let (low, high) = (2 * n, 2 * n + 1);
    let bar = codend
        .net
        .twines
        .iter()
        .find(|t| (t.a, t.b) == (low, high) || (t.a, t.b) == (high, low));
    let bar = bar.expect("the bar of row 1, column 0");
    shape[high] = shape[low] + (shape[high] - shape[low]).normalize() * (1e-10 * bar.rest_length);
    let (with, without) = energies(&codend, &shape, weak_law());
    let g = bending_gradient(&with, &without, &vec![0.0; with.dim()]);
    let largest = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Every other corner's arm is at least half a bar long (or it fades too): k_b · π over
    // half a bar, times the few corners at a knot.
    let bound = 8.0 * K_B * PI / (0.5 * bar.rest_length);
    assert!(
        largest.is_finite() && largest <= bound,
        "{largest:e} N against {bound:e} N"
    );
}

/// The fade of a slack twine's bending is exercised by the derivative tests above: their
/// random shapes put arms between half and all of their rest length.
#[test]
fn the_random_shapes_have_arms_in_the_fade() {
    let mut rng = SmallRng::seed_from_u64(14);
    for mesh in families() {
        let codend = small(mesh);
        let shape = random_shape(&codend, &mut rng);
        let fading = codend
            .corners
            .iter()
            .flat_map(|c| c.twines)
            .filter(|&t| {
                let twine = codend.net.twines[t];
                let stretch = (shape[twine.b] - shape[twine.a]).norm() / twine.rest_length;
                (0.5..1.0).contains(&stretch)
            })
            .count();
        assert!(fading > 0, "{}: no arm in the fade", mesh.name());
    }
}
