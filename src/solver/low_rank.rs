//! A kept factorisation `M` corrected by a low-rank symmetric change `W C Wᵀ` (`C` diagonal):
//! solves with `M + W C Wᵀ` by Woodbury's identity,
//!
//! `(M + W C Wᵀ)⁻¹ v = y − Z S⁻¹ Wᵀ y`,  `y = M⁻¹ v`,  `Z = M⁻¹ W`,  `S = C⁻¹ + Wᵀ Z`,
//!
//! `Z` formed by solves with `M` (a few columns per pass over the factor) at the first use
//! after the columns are set, `S` (as many rows as columns, a dozen at most) inverted densely.
//! Each solve after that costs one solve with `M` and two passes over the columns. `M` need
//! not be symmetric (an LU): only `M⁻¹` is applied.

use nalgebra::DMatrix;

/// A low-rank correction of a factorisation, for vectors of one dimension.
#[derive(Clone, Debug)]
pub struct LowRankCorrection {
    dim: usize,
    capacity: usize,
    /// Columns in use.
    columns: usize,
    /// `W`, column-major, `dim × capacity` (the first `columns` in use).
    w: Vec<f64>,
    /// `Z = M⁻¹ W` once formed.
    z: Vec<f64>,
    /// The diagonal of `C`.
    c: Vec<f64>,
    /// `S⁻¹`, row-major, `columns × columns`, once formed.
    s_inverse: Vec<f64>,
    /// Whether `Z` and `S⁻¹` belong to the present columns and factorisation.
    formed: bool,
    /// Scratch: `Wᵀ y`.
    projections: Vec<f64>,
}

impl LowRankCorrection {
    /// No correction yet, room for `capacity` columns of `dim` entries (allocated now).
    pub fn new(dim: usize, capacity: usize) -> Self {
        LowRankCorrection {
            dim,
            capacity,
            columns: 0,
            w: vec![0.0; dim * capacity],
            z: vec![0.0; dim * capacity],
            c: Vec::with_capacity(capacity),
            s_inverse: Vec::with_capacity(capacity * capacity),
            formed: false,
            projections: Vec::with_capacity(capacity),
        }
    }

    /// Drops every column: solves are `M⁻¹` alone.
    pub fn clear(&mut self) {
        self.columns = 0;
        self.c.clear();
        self.formed = false;
    }

    /// Adds a column `w` with weight `c` (`c ≠ 0`, finite): a zeroed slice for the caller to
    /// fill, or `None` when the correction is full.
    pub fn push(&mut self, c: f64) -> Option<&mut [f64]> {
        if self.columns == self.capacity || !(c != 0.0 && c.is_finite()) {
            return None;
        }
        let column = &mut self.w[self.columns * self.dim..(self.columns + 1) * self.dim];
        column.fill(0.0);
        self.columns += 1;
        self.c.push(c);
        self.formed = false;
        Some(column)
    }

    /// `v ← (M + W C Wᵀ)⁻¹ r` given `v = M⁻¹ r`; `solve(columns, count)` applies `M⁻¹` in
    /// place to `count` contiguous columns (at most `per_pass` at a time). Where `S` is
    /// singular the columns are dropped and `v` stays `M⁻¹ r`.
    pub fn apply(
        &mut self,
        v: &mut [f64],
        per_pass: usize,
        mut solve: impl FnMut(&mut [f64], usize),
    ) {
        let (n, dim) = (self.columns, self.dim);
        if n == 0 {
            return;
        }
        assert_eq!(v.len(), dim, "a vector of the correction's dimension");
        if !self.formed && !self.form(per_pass.max(1), &mut solve) {
            self.clear();
            return;
        }
        self.projections.clear();
        for i in 0..n {
            let w = &self.w[i * dim..(i + 1) * dim];
            self.projections
                .push(w.iter().zip(v.iter()).map(|(a, b)| a * b).sum());
        }
        for j in 0..n {
            let s = &self.s_inverse[j * n..(j + 1) * n];
            let y: f64 = s.iter().zip(&self.projections).map(|(a, b)| a * b).sum();
            if y != 0.0 {
                for (vi, zi) in v.iter_mut().zip(&self.z[j * dim..(j + 1) * dim]) {
                    *vi -= y * zi;
                }
            }
        }
    }

    /// Forms `Z = M⁻¹ W` and `S⁻¹`; `false` where `S` is singular or not finite.
    fn form(&mut self, per_pass: usize, solve: &mut impl FnMut(&mut [f64], usize)) -> bool {
        let (n, dim) = (self.columns, self.dim);
        self.z[..n * dim].copy_from_slice(&self.w[..n * dim]);
        let mut first = 0;
        while first < n {
            let count = (n - first).min(per_pass);
            solve(&mut self.z[first * dim..(first + count) * dim], count);
            first += count;
        }
        let s = DMatrix::from_fn(n, n, |i, j| {
            let wz: f64 = self.w[i * dim..(i + 1) * dim]
                .iter()
                .zip(&self.z[j * dim..(j + 1) * dim])
                .map(|(a, b)| a * b)
                .sum();
            wz + if i == j { 1.0 / self.c[i] } else { 0.0 }
        });
        let Some(inverse) = s.lu().try_inverse() else {
            return false;
        };
        if inverse.iter().any(|x| !x.is_finite()) {
            return false;
        }
        self.s_inverse.clear();
        for j in 0..n {
            self.s_inverse.extend((0..n).map(|i| inverse[(j, i)]));
        }
        self.formed = true;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M` tridiagonal, not symmetric; its inverse applied by dense LU.
    fn matrix(n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| match i as i64 - j as i64 {
            0 => 4.0 + 0.1 * i as f64,
            1 => -1.0,
            -1 => -0.5,
            _ => 0.0,
        })
    }

    /// The corrected solve inverts `M + W C Wᵀ`: applied to `(M + W C Wᵀ) x` it gives `x`
    /// back, for weights of both signs (a stiffness gained and one lost).
    #[test]
    fn the_corrected_solve_inverts_the_changed_matrix() {
        let n = 12;
        let m = matrix(n);
        let lu = m.clone().lu();
        let solve = |v: &mut [f64], count: usize| {
            for column in v.chunks_mut(n).take(count) {
                let x = lu
                    .solve(&nalgebra::DVector::from_column_slice(column))
                    .unwrap();
                column.copy_from_slice(x.as_slice());
            }
        };
        let mut correction = LowRankCorrection::new(n, 3);
        let weights = [250.0, -1.5, 40.0];
        let mut changed = m.clone();
        for (k, &c) in weights.iter().enumerate() {
            let column = correction.push(c).expect("room for three");
            // A twine-like column: +u at one node, −u at another.
            column[k] = 0.6;
            column[k + 4] = -0.6;
            column[k + 1] = 0.8;
            column[k + 5] = -0.8;
            let w = nalgebra::DVector::from_column_slice(column);
            changed += &w * w.transpose() * c;
        }
        assert!(correction.push(1.0).is_none(), "full at its capacity");
        let x = nalgebra::DVector::from_fn(n, |i, _| (i as f64 * 0.7).sin());
        let r = &changed * &x;
        let mut v = r.as_slice().to_vec();
        solve(&mut v, 1);
        // One column per pass: the formation's batching is exercised too.
        correction.apply(&mut v, 1, solve);
        for i in 0..n {
            // Dense solves of a well-conditioned 12×12 system: rounding near 1e-13.
            assert!((v[i] - x[i]).abs() < 1e-11, "{i}: {} vs {}", v[i], x[i]);
        }
        // Cleared, the solve is M⁻¹ alone.
        correction.clear();
        let mut u = r.as_slice().to_vec();
        solve(&mut u, 1);
        let plain = u.clone();
        correction.apply(&mut u, 1, solve);
        assert_eq!(u, plain);
    }
}
