//! What the derivative tests compare with: the paper's energy density (2.7) by hand, the
//! Hessian by differences of the gradient plus the slack regularisation block documented on
//! `SlackStiffness`, and the entry-by-entry comparison of two matrices.

use crate::cases::Case;
use crate::common::fd_hessian;
use crate::H;
use codend::model::{SlackStiffness, TotalEnergy};
use nalgebra::{DMatrix, Matrix3};

/// The paper's (2.7) energy density by hand, `Σ k_p/(p+1) (t−1)_+^(p+1)`.
pub fn hand_energy_density(k: &[f64], t: f64) -> f64 {
    let s = (t - 1.0).max(0.0);
    k.iter()
        .enumerate()
        .map(|(p, kp)| kp / (p as f64 + 2.0) * s.powi(p as i32 + 2))
        .sum()
}

/// FD of the gradient plus the documented slack regularisation blocks.
pub fn expected_regularised_hessian(
    case: &Case,
    energy: &TotalEnergy,
    slack: SlackStiffness,
) -> DMatrix<f64> {
    let mut m = fd_hessian(energy, &case.z, H);
    let k1 = case.law.k[0];
    for t in &case.net.twines {
        let d = case.at[t.b] - case.at[t.a];
        let length = d.norm();
        if length / t.rest_length > 1.0 {
            continue;
        }
        let u = d / length;
        let uu = u * u.transpose();
        let axial = slack.axial_fraction * k1 / t.rest_length;
        let sideways = slack.sideways_fraction * k1 / length;
        let block: Matrix3<f64> = uu * axial + (Matrix3::identity() - uu) * sideways;
        let ua = energy.unknown_of(t.a);
        let ub = energy.unknown_of(t.b);
        for (p, q, sign) in [(ua, ua, 1.0), (ub, ub, 1.0), (ua, ub, -1.0), (ub, ua, -1.0)] {
            if let (Some(p), Some(q)) = (p, q) {
                for i in 0..3 {
                    for j in 0..3 {
                        m[(3 * p + i, 3 * q + j)] += sign * block[(i, j)];
                    }
                }
            }
        }
    }
    m
}

/// Largest absolute entry.
pub fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}

pub fn assert_matrices_close(actual: &DMatrix<f64>, expected: &DMatrix<f64>, what: &str) {
    // Central differences of the gradient: truncation h²·I''''/6 and rounding ε·|g|/h are
    // both below 1e-7 of the largest entry here; 1e-6 leaves a margin of ten.
    let tol = 1e-6 * (1.0 + max_abs(expected));
    for i in 0..expected.nrows() {
        for j in 0..expected.ncols() {
            let (a, e) = (actual[(i, j)], expected[(i, j)]);
            assert!(
                (a - e).abs() <= tol,
                "{what}: entry ({i}, {j}) is {a}, finite differences give {e} (tol {tol:e})"
            );
        }
    }
}
