//! A kept factorisation `M` corrected by a low-rank symmetric change `W C Wᵀ` (`C` diagonal):
//! solves with `M + W C Wᵀ` by Woodbury's identity,
//!
//! `(M + W C Wᵀ)⁻¹ v = y − Z S⁻¹ Wᵀ y`,  `y = M⁻¹ v`,  `Z = M⁻¹ W`,  `S = C⁻¹ + Wᵀ Z`,
//!
//! `Z` formed by solves with `M` (a few columns per pass over the factor) at the first use
//! after the columns are set, `S` (as many rows as columns, a dozen at most) inverted densely.
//! Each solve after that costs one solve with `M` and two passes over the columns. `M` need
//! not be symmetric (an LU): only `M⁻¹` is applied.
//!
//! Columns may carry a key (`retain_keys`, `set_weight`, `push_keyed`): a column kept from
//! one set of columns to the next keeps its `Z` column and its entries of `Wᵀ Z`, and only the
//! new columns are solved for; a new weight costs the dense inversion of `S` alone. The caller
//! keeps `M` the same while it keeps columns (`clear` at a new factorisation).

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
    /// The caller's key of each column in use (`usize::MAX`: none).
    keys: Vec<usize>,
    /// Columns `0..solved` have their `Z` column and their entries of `Wᵀ Z` computed with
    /// the present `M`.
    solved: usize,
    /// `Wᵀ Z` of the solved columns, row-major with `capacity` columns a row.
    wz: Vec<f64>,
    /// `S⁻¹`, row-major, `columns × columns`, once formed.
    s_inverse: Vec<f64>,
    /// Whether `Z` and `S⁻¹` belong to the present columns and factorisation.
    formed: bool,
    /// Scratch: `Wᵀ y`.
    projections: Vec<f64>,
    /// Scratch: the columns [`LowRankCorrection::retain_keys`] keeps.
    kept: Vec<usize>,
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
            keys: Vec::with_capacity(capacity),
            solved: 0,
            wz: vec![0.0; capacity * capacity],
            s_inverse: Vec::with_capacity(capacity * capacity),
            formed: false,
            projections: Vec::with_capacity(capacity),
            kept: Vec::with_capacity(capacity),
        }
    }

    /// Drops every column: solves are `M⁻¹` alone.
    pub fn clear(&mut self) {
        self.columns = 0;
        self.c.clear();
        self.keys.clear();
        self.solved = 0;
        self.formed = false;
    }

    /// Drops the columns whose key `keep` refuses (the others keep their order, their `Z`
    /// columns and their entries of `Wᵀ Z`).
    pub fn retain_keys(&mut self, keep: impl Fn(usize) -> bool) {
        let (dim, cap) = (self.dim, self.capacity);
        let mut kept = std::mem::take(&mut self.kept);
        kept.clear();
        kept.extend((0..self.columns).filter(|&i| keep(self.keys[i])));
        if kept.len() == self.columns {
            self.kept = kept;
            return;
        }
        let solved = kept.iter().filter(|&&i| i < self.solved).count();
        // Each destination precedes its source (the kept indices increase), so copies in
        // increasing order never overwrite a source still to be read.
        for (to, &from) in kept.iter().enumerate() {
            if to != from {
                self.w.copy_within(from * dim..(from + 1) * dim, to * dim);
                self.z.copy_within(from * dim..(from + 1) * dim, to * dim);
                self.c[to] = self.c[from];
                self.keys[to] = self.keys[from];
            }
        }
        for (i, &from_i) in kept[..solved].iter().enumerate() {
            for (j, &from_j) in kept[..solved].iter().enumerate() {
                self.wz[i * cap + j] = self.wz[from_i * cap + from_j];
            }
        }
        self.columns = kept.len();
        self.c.truncate(self.columns);
        self.keys.truncate(self.columns);
        self.solved = solved;
        self.formed = false;
        self.kept = kept;
    }

    /// Sets the weight of the column of `key` to `c`; `false` where no column has that key
    /// or `c` is not a finite nonzero number (the column then stays as it was).
    pub fn set_weight(&mut self, key: usize, c: f64) -> bool {
        if !(c != 0.0 && c.is_finite()) {
            return false;
        }
        match self.keys[..self.columns].iter().position(|&k| k == key) {
            Some(i) => {
                if self.c[i] != c {
                    self.c[i] = c;
                    self.formed = false;
                }
                true
            }
            None => false,
        }
    }

    /// [`LowRankCorrection::push`] with a key for [`LowRankCorrection::retain_keys`] and
    /// [`LowRankCorrection::set_weight`].
    pub fn push_keyed(&mut self, key: usize, c: f64) -> Option<&mut [f64]> {
        self.push(c)?;
        *self.keys.last_mut().expect("pushed") = key;
        let i = self.columns - 1;
        Some(&mut self.w[i * self.dim..(i + 1) * self.dim])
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
        self.keys.push(usize::MAX);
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
        let (n, dim, cap, solved) = (self.columns, self.dim, self.capacity, self.solved);
        if solved < n {
            self.z[solved * dim..n * dim].copy_from_slice(&self.w[solved * dim..n * dim]);
            let mut first = solved;
            while first < n {
                let count = (n - first).min(per_pass);
                solve(&mut self.z[first * dim..(first + count) * dim], count);
                first += count;
            }
            for i in 0..n {
                for j in 0..n {
                    if i >= solved || j >= solved {
                        self.wz[i * cap + j] = self.w[i * dim..(i + 1) * dim]
                            .iter()
                            .zip(&self.z[j * dim..(j + 1) * dim])
                            .map(|(a, b)| a * b)
                            .sum();
                    }
                }
            }
            self.solved = n;
        }
        let s = DMatrix::from_fn(n, n, |i, j| {
            self.wz[i * cap + j] + if i == j { 1.0 / self.c[i] } else { 0.0 }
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

    /// Columns kept by key from one set to the next (their `Z` columns and `Wᵀ Z` entries
    /// reused), a weight changed, one dropped and one added: the solve inverts the matrix of
    /// the present columns and weights, only the new column is solved for.
    #[test]
    fn kept_columns_are_reused_and_the_solve_inverts_the_present_change() {
        let n = 12;
        let m = matrix(n);
        let lu = m.clone().lu();
        let solves = std::cell::Cell::new(0);
        let solve = |v: &mut [f64], count: usize| {
            for column in v.chunks_mut(n).take(count) {
                solves.set(solves.get() + 1);
                let x = lu
                    .solve(&nalgebra::DVector::from_column_slice(column))
                    .unwrap();
                column.copy_from_slice(x.as_slice());
            }
        };
        let column_of = |k: usize| {
            let mut w = vec![0.0; n];
            w[k] = 0.6;
            w[k + 4] = -0.6;
            w[k + 1] = 0.8;
            w[k + 5] = -0.8;
            w
        };
        let check = |correction: &mut LowRankCorrection, present: &[(usize, f64)]| {
            let mut changed = m.clone();
            for &(k, c) in present {
                let w = nalgebra::DVector::from_vec(column_of(k));
                changed += &w * w.transpose() * c;
            }
            let x = nalgebra::DVector::from_fn(n, |i, _| (i as f64 * 0.7).cos());
            let r = &changed * &x;
            let mut v = r.as_slice().to_vec();
            solve(&mut v, 1);
            correction.apply(&mut v, 2, solve);
            for i in 0..n {
                // Dense solves of a well-conditioned 12×12 system: rounding near 1e-13.
                assert!((v[i] - x[i]).abs() < 1e-11, "{i}: {} vs {}", v[i], x[i]);
            }
        };
        let mut correction = LowRankCorrection::new(n, 4);
        for (k, c) in [(0, 250.0), (2, -1.5), (5, 40.0)] {
            correction
                .push_keyed(10 + k, c)
                .expect("room")
                .copy_from_slice(&column_of(k));
        }
        check(&mut correction, &[(0, 250.0), (2, -1.5), (5, 40.0)]);
        // The first solve of the right-hand side, then the three columns.
        assert_eq!(solves.get(), 4);
        // Key 12 (k = 2) goes, key 10 gets a new weight, k = 6 comes.
        correction.retain_keys(|key| [10, 15, 16].contains(&key));
        assert!(correction.set_weight(10, 90.0));
        assert!(correction.set_weight(15, 40.0));
        assert!(!correction.set_weight(16, 1.0), "no column of key 16 yet");
        assert!(!correction.set_weight(10, f64::NAN), "not a weight");
        correction
            .push_keyed(16, -3.0)
            .expect("room")
            .copy_from_slice(&column_of(6));
        solves.set(0);
        check(&mut correction, &[(0, 90.0), (5, 40.0), (6, -3.0)]);
        // The right-hand side's solve and the new column's alone.
        assert_eq!(solves.get(), 2);
    }
}
