//! The model's derivatives: gradient and Hessian of `TotalEnergy` against central finite
//! differences on random nets (random graphs with repeated twines, random rest lengths so that
//! some twines are slack and some taut, random fixed sets, random loads) and random laws
//! (linear, the paper's cubic, quartics with positive coefficients), plus property tests:
//! frame indifference (translation, rotation), Hessian symmetry, positive (semi)definiteness,
//! directional derivatives, and the displacement bookkeeping (reference + z).
//!
//! Slack twines: the Hessian is exact except that a slack twine gets the regularisation block
//! documented on `SlackStiffness` (`a·uuᵀ + s·(I − uuᵀ)`, `a = axial_fraction·k1/l0`,
//! `s = sideways_fraction·k1/L`). Tests check both the exact Hessian (fractions zero) and the
//! default one against finite differences plus that documented block.
//!
//! Helpers: the random nets, seeded and as proptest strategies (`derivatives/cases.rs`), and
//! what the derivatives are compared with (`derivatives/expected.rs`).

#[path = "derivatives/cases.rs"]
mod cases;
mod common;
#[path = "derivatives/expected.rs"]
mod expected;

use cases::{anchored, arb_case, arb_point, arb_spec, build, random_cases, random_spec};
use codend::model::{SlackStiffness, TotalEnergy};
use common::{dense_hessian, fd_gradient, fd_hessian, gradient, norm};
use expected::{assert_matrices_close, expected_regularised_hessian, hand_energy_density, max_abs};
use nalgebra::{DMatrix, Rotation3, Vector3};
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Finite-difference step, m. The nets span ~2 m with twines ≥ 0.1 m and every twine is at
/// least 2 % away from the kink of W at t = 1 (where W'' jumps), so ±h never crosses it.
const H: f64 = 1e-6;

/// Exact zero regularisation: the Hessian is then the exact second derivative everywhere.
const EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

#[test]
fn energy_value_is_the_papers_sum_over_twines_minus_the_load_work() {
    for case in random_cases(11, 100) {
        let energy = case.energy(SlackStiffness::default(), true);
        let k = &case.law.k;
        let elastic: f64 = case
            .net
            .twines
            .iter()
            .map(|t| t.rest_length * hand_energy_density(k, case.stretch(t)))
            .sum();
        let work: f64 = case
            .free_nodes()
            .iter()
            .map(|&i| case.loads[i].dot(&case.at[i]))
            .sum();
        let absolute = energy.value(&case.z) + energy.value_offset();
        // Sums of ≤ 20 terms of size ≤ ~1e3 J: rounding ~1e-13 relative.
        let tol = 1e-11 * (1.0 + elastic.abs() + work.abs());
        assert!(
            (absolute - (elastic - work)).abs() <= tol,
            "I = {absolute}, by hand {}",
            elastic - work
        );
    }
}

#[test]
fn unknowns_are_three_per_free_node_in_increasing_id() {
    for case in random_cases(12, 50) {
        let energy = case.energy(SlackStiffness::default(), true);
        let free = case.free_nodes();
        assert_eq!(energy.dim(), 3 * free.len());
        assert_eq!(energy.free_nodes(), &free[..]);
        for (f, &node) in free.iter().enumerate() {
            assert_eq!(energy.unknown_of(node), Some(f));
        }
        let positions = common::positions_of(&energy, &case.z);
        for (i, p) in positions.iter().enumerate() {
            // x_ref + z for free nodes, x_ref for fixed: one rounding of an addition.
            assert!((p - case.at[i]).norm() <= 1e-15 * (1.0 + case.at[i].norm()) * 4.0);
            if case.net.fixed[i] {
                assert_eq!(*p, case.net.nodes[i], "fixed node {i} moved");
            }
        }
    }
}

#[test]
fn gradient_matches_central_differences_on_random_nets() {
    for (n, case) in random_cases(1, 200).iter().enumerate() {
        let energy = case.energy(SlackStiffness::default(), true);
        let g = gradient(&energy, &case.z);
        let fd = fd_gradient(&energy, &case.z, H);
        let scale = g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        // Central differences: truncation h²·I'''/6 and rounding ε·|I|/h are ≲ 1e-7 of the
        // largest force (|I| ≲ 1e3 J, forces ≲ 1e3 N, h = 1e-6 m).
        let tol = 1e-6 * (1.0 + scale);
        for j in 0..g.len() {
            assert!(
                (g[j] - fd[j]).abs() <= tol,
                "case {n}, unknown {j}: gradient {} vs FD {} (law {:?})",
                g[j],
                fd[j],
                case.law.k
            );
        }
    }
}

#[test]
fn gradient_is_the_sum_of_twine_pulls_minus_loads() {
    // The documented ∂e/∂x_b = T(t) d/L, written with the hand law; the residual is its norm.
    for case in random_cases(2, 100) {
        let energy = case.energy(SlackStiffness::default(), true);
        let g = gradient(&energy, &case.z);
        let mut force: Vec<Vector3<f64>> = case.loads.iter().map(|f| -f).collect();
        for t in &case.net.twines {
            let d = case.at[t.b] - case.at[t.a];
            let pull = d * (common::hand_tension(&case.law.k, case.stretch(t)) / d.norm());
            force[t.b] += pull;
            force[t.a] -= pull;
        }
        let mut largest: f64 = 0.0;
        for (f, &node) in case.free_nodes().iter().enumerate() {
            let gv = Vector3::new(g[3 * f], g[3 * f + 1], g[3 * f + 2]);
            // Different summation order of ≤ 20 pulls of ≤ 1e3 N.
            assert!((gv - force[node]).norm() <= 1e-9 * (1.0 + force[node].norm()));
            largest = largest.max(gv.norm());
        }
        let r = TotalEnergy::max_nodal_force(&g);
        // max over nodes of |g_i| with the same numbers: one rounding of a square root.
        assert!((r - largest).abs() <= 1e-14 * (1.0 + largest));
    }
}

#[test]
fn exact_hessian_matches_differences_of_the_gradient_slack_twines_included() {
    let mut slack_seen = 0;
    for case in random_cases(3, 120) {
        let energy = case.energy(EXACT, true);
        slack_seen += case
            .net
            .twines
            .iter()
            .filter(|t| case.stretch(t) < 1.0)
            .count();
        let h = dense_hessian(&energy, &case.z);
        let fd = fd_hessian(&energy, &case.z, H);
        assert_matrices_close(&h, &fd, "exact Hessian");
    }
    assert!(slack_seen > 0, "no slack twine was generated");
}

#[test]
fn default_hessian_is_differences_plus_the_documented_slack_block() {
    // The default fractions give blocks below the FD tolerance on stiff twines, so a large
    // regularisation is checked too: there a wrong axial or sideways term would show.
    for slack in [
        SlackStiffness::default(),
        SlackStiffness {
            axial_fraction: 0.3,
            sideways_fraction: 0.05,
        },
    ] {
        for case in random_cases(4, 120) {
            let energy = case.energy(slack, true);
            let h = dense_hessian(&energy, &case.z);
            let expected = expected_regularised_hessian(&case, &energy, slack);
            assert_matrices_close(&h, &expected, "regularised Hessian");
        }
    }
}

#[test]
fn regularisation_touches_only_slack_twines() {
    // A net whose twines are all taut: default and zero regularisation give the same values.
    let mut rng = SmallRng::seed_from_u64(5);
    let mut checked = 0;
    while checked < 50 {
        let mut spec = random_spec(&mut rng);
        for t in spec.twines.iter_mut() {
            t.2 = rng.gen_range(1.02..1.3);
        }
        let Some(case) = build(spec) else { continue };
        let a = dense_hessian(&case.energy(SlackStiffness::default(), true), &case.z);
        let b = dense_hessian(&case.energy(EXACT, true), &case.z);
        assert_eq!(
            a, b,
            "taut net: the regularisation must not change the Hessian"
        );
        checked += 1;
    }
}

#[test]
fn hessian_pattern_is_a_sorted_lower_triangle_with_the_diagonal_first() {
    for case in random_cases(6, 100) {
        let energy = case.energy(SlackStiffness::default(), true);
        let p = energy.pattern();
        let n = energy.dim();
        assert_eq!(p.dim, n);
        assert_eq!(p.col_ptr.len(), n + 1);
        assert_eq!(p.col_ptr[0], 0);
        assert_eq!(*p.col_ptr.last().unwrap(), p.row_idx.len());
        for col in 0..n {
            let rows = &p.row_idx[p.col_ptr[col]..p.col_ptr[col + 1]];
            assert_eq!(
                rows.first(),
                Some(&col),
                "column {col} must start with its diagonal"
            );
            assert!(
                rows.windows(2).all(|w| w[0] < w[1]),
                "column {col} unsorted: {rows:?}"
            );
            assert!(rows.iter().all(|&r| r < n));
        }
        // Every pair of free nodes joined by a twine has its 3×3 block in the pattern.
        for t in &case.net.twines {
            if let (Some(a), Some(b)) = (energy.unknown_of(t.a), energy.unknown_of(t.b)) {
                let (lo, hi) = (a.min(b), a.max(b));
                for j in 3 * lo..3 * lo + 3 {
                    let rows = &p.row_idx[p.col_ptr[j]..p.col_ptr[j + 1]];
                    for i in 3 * hi..3 * hi + 3 {
                        assert!(rows.contains(&i), "({i}, {j}) missing for twine {t:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn moving_the_reference_does_not_change_value_or_gradient() {
    // x = x_ref + z: the same positions from two references give the same absolute energy
    // and the same forces (the displacement form is bookkeeping only).
    for case in random_cases(7, 100) {
        let from_ref = case.energy(SlackStiffness::default(), true);
        let mut at_point = case.energy(SlackStiffness::default(), true);
        at_point.set_reference(&case.at);
        let zero = vec![0.0; case.z.len()];
        let i1 = from_ref.value(&case.z) + from_ref.value_offset();
        let i2 = at_point.value(&zero) + at_point.value_offset();
        let g1 = gradient(&from_ref, &case.z);
        let g2 = gradient(&at_point, &zero);
        // Different roundings of x_ref + z (~1e-16 m) times stiffness ≤ ~1e6 N/m.
        assert!((i1 - i2).abs() <= 1e-10 * (1.0 + i1.abs()), "{i1} vs {i2}");
        for j in 0..g1.len() {
            assert!(
                (g1[j] - g2[j]).abs() <= 1e-8 * (1.0 + g1[j].abs()),
                "{} vs {}",
                g1[j],
                g2[j]
            );
        }
    }
}

// ---------------------------------------------------------------- property tests (proptest)

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn elastic_energy_is_translation_invariant(case in arb_case(), shift in arb_point(3.0)) {
        // Loads zero: translating every node (fixed ones too, through the reference) leaves
        // the energy and the forces unchanged.
        let c = Vector3::new(shift[0], shift[1], shift[2]);
        let energy = case.energy(SlackStiffness::default(), false);
        let mut moved = case.energy(SlackStiffness::default(), false);
        let shifted: Vec<_> = case.net.nodes.iter().map(|p| p + c).collect();
        moved.set_reference(&shifted);
        let (e0, e1) = (energy.value(&case.z), moved.value(&case.z));
        let (g0, g1) = (gradient(&energy, &case.z), gradient(&moved, &case.z));
        // Rounding of x + c (|x + c| ≲ 5 m: ~1e-15 m) times stiffness ≲ 1e6 N/m.
        prop_assert!((e0 - e1).abs() <= 1e-9 * (1.0 + e0.abs()), "{} vs {}", e0, e1);
        for j in 0..g0.len() {
            prop_assert!((g0[j] - g1[j]).abs() <= 1e-7 * (1.0 + g0[j].abs()));
        }
    }

    #[test]
    fn free_net_feels_no_net_force_and_no_energy_change_under_translation(
        mut spec in arb_spec(), shift in arb_point(0.5)
    ) {
        // Every node free: moving all unknowns by c changes nothing, and the internal forces
        // sum to zero node by node (Newton's third law).
        spec.fixed.iter_mut().for_each(|f| *f = false);
        let Some(case) = build(spec) else { return Ok(()) };
        let energy = case.energy(SlackStiffness::default(), false);
        let moved: Vec<f64> = case.z.iter().enumerate().map(|(j, v)| v + shift[j % 3]).collect();
        let (e0, e1) = (energy.value(&case.z), energy.value(&moved));
        // Rounding of z + c, as above.
        prop_assert!((e0 - e1).abs() <= 1e-9 * (1.0 + e0.abs()));
        let g = gradient(&energy, &case.z);
        let scale = g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for axis in 0..3 {
            let total: f64 = g.iter().skip(axis).step_by(3).sum();
            // A sum of ≤ 20 pulls that cancel exactly in exact arithmetic.
            prop_assert!(total.abs() <= 1e-12 * (1.0 + scale) * 20.0, "net force {}", total);
        }
    }

    #[test]
    fn elastic_energy_is_rotation_invariant(case in arb_case(), axis in arb_point(1.0), angle in -3.0..3.0f64) {
        // Frame indifference: rotating every node rotates the forces and keeps the energy.
        prop_assume!(Vector3::new(axis[0], axis[1], axis[2]).norm() > 0.1);
        let q = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::new(axis[0], axis[1], axis[2])),
            angle,
        );
        let energy = case.energy(SlackStiffness::default(), false);
        let mut rotated = case.energy(SlackStiffness::default(), false);
        let reference: Vec<_> = case.net.nodes.iter().map(|p| q * p).collect();
        rotated.set_reference(&reference);
        let zr: Vec<f64> = case
            .z
            .chunks(3)
            .flat_map(|v| {
                let w = q * Vector3::new(v[0], v[1], v[2]);
                [w.x, w.y, w.z]
            })
            .collect();
        let (e0, e1) = (energy.value(&case.z), rotated.value(&zr));
        // Rounding of the rotation (~1e-16 relative on ~2 m) times stiffness ≲ 1e6 N/m.
        prop_assert!((e0 - e1).abs() <= 1e-9 * (1.0 + e0.abs()), "{} vs {}", e0, e1);
        let (g0, g1) = (gradient(&energy, &case.z), gradient(&rotated, &zr));
        let scale = g0.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for (a, b) in g0.chunks(3).zip(g1.chunks(3)) {
            let back = q.inverse() * Vector3::new(b[0], b[1], b[2]);
            prop_assert!((back - Vector3::new(a[0], a[1], a[2])).norm() <= 1e-9 * (1.0 + scale));
        }
    }

    #[test]
    fn hessian_is_symmetric_and_equals_differences_of_the_gradient(case in arb_case()) {
        // The rebuilt matrix is symmetric by construction (lower triangle mirrored); the FD
        // matrix is not symmetrised, so matching it in both triangles checks the symmetry of
        // the true second derivative and that the stored triangle is the right one.
        let energy = case.energy(EXACT, true);
        let h = dense_hessian(&energy, &case.z);
        prop_assert_eq!(&h, &h.transpose());
        let fd = fd_hessian(&energy, &case.z, H);
        // As in assert_matrices_close: FD error ≲ 1e-7 of the largest entry.
        let tol = 1e-6 * (1.0 + max_abs(&fd));
        prop_assert!((&fd - &fd.transpose()).amax() <= tol, "FD Hessian not symmetric");
        prop_assert!((&h - &fd).amax() <= tol, "Hessian differs from FD by {}", (&h - &fd).amax());
    }

    #[test]
    fn hessian_is_positive_semidefinite(case in arb_case(), x in prop::collection::vec(-1.0..1.0f64, 30)) {
        // Every twine block W''/l0 uuᵀ + T/L (I − uuᵀ) is PSD (W'' > 0, T ≥ 0) and the
        // regularised slack block is PSD, so is their assembly.
        let energy = case.energy(EXACT, true);
        let h = dense_hessian(&energy, &case.z);
        let n = energy.dim();
        let v = DMatrix::from_iterator(n, 1, x.iter().cycle().take(n).cloned());
        let q = (v.transpose() * &h * &v)[(0, 0)];
        // Rounding of a quadratic form: ε·n·|H|·|x|².
        prop_assert!(q >= -1e-13 * n as f64 * (1.0 + max_abs(&h)) * v.norm_squared(), "xᵀHx = {}", q);
        let lambda = common::smallest_eigenvalue(&h);
        // Eigenvalue rounding: ε·n·|H|.
        prop_assert!(lambda >= -1e-13 * n as f64 * (1.0 + max_abs(&h)), "λ_min = {}", lambda);
    }

    #[test]
    fn regularised_hessian_of_an_anchored_net_is_positive_definite(case in arb_case()) {
        // With the default slack stiffness every twine block is positive definite; when every
        // free node is tied to a fixed one no rigid motion is left, so a dense Cholesky exists.
        prop_assume!(anchored(&case.net));
        let energy = case.energy(SlackStiffness::default(), true);
        let h = dense_hessian(&energy, &case.z);
        prop_assert!(nalgebra::Cholesky::new(h.clone()).is_some(), "not positive definite: {}", h);
    }

    #[test]
    fn directional_derivatives_agree_with_value_and_gradient(
        case in arb_case(), d in prop::collection::vec(-1.0..1.0f64, 30)
    ) {
        let energy = case.energy(EXACT, true);
        let n = energy.dim();
        let dir: Vec<f64> = d.iter().cycle().take(n).cloned().collect();
        prop_assume!(norm(&dir) > 1e-3);
        let along = |s: f64| -> Vec<f64> { case.z.iter().zip(&dir).map(|(z, d)| z + s * d).collect() };
        let g = gradient(&energy, &case.z);
        let slope: f64 = g.iter().zip(&dir).map(|(g, d)| g * d).sum();
        let fd_slope = (energy.value(&along(H)) - energy.value(&along(-H))) / (2.0 * H);
        let scale = g.iter().fold(0.0_f64, |a, v| a.max(v.abs())) * norm(&dir);
        // As for the gradient test: FD error ≲ 1e-7 of |g|·|d|.
        prop_assert!((slope - fd_slope).abs() <= 1e-6 * (1.0 + scale), "{} vs {}", slope, fd_slope);
        // Second order: (g(z + hd) − g(z − hd)) / 2h = H d.
        let h = dense_hessian(&energy, &case.z);
        let hd = &h * DMatrix::from_vec(n, 1, dir.clone());
        let (gp, gm) = (gradient(&energy, &along(H)), gradient(&energy, &along(-H)));
        let hscale = max_abs(&h) * norm(&dir);
        for j in 0..n {
            let fd = (gp[j] - gm[j]) / (2.0 * H);
            prop_assert!((hd[(j, 0)] - fd).abs() <= 1e-6 * (1.0 + hscale), "{}: {} vs {}", j, hd[(j, 0)], fd);
        }
    }
}
