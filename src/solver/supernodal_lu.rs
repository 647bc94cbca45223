//! The numeric factorisation `P A Pᵀ = L U` without pivoting of a matrix whose pattern is
//! the symmetric one of a Cholesky structure (`supernodal_factor.rs`): the Jacobian
//! `J = H_el − ∂f/∂x` of a net under loads that follow it (Morison drag couples the two ends
//! of a twine, as the elastic Hessian does), factorised on the Hessian's own supernodes.
//!
//! `L` (unit diagonal) and `Uᵀ` are stored in two arrays of the Cholesky factor's layout, so
//! the left-looking loop, its lists of descendants and its updates are the Cholesky's with the
//! update's factor taken from the other triangle (`update` with two sources), and the solve is
//! the supernodal forward substitution with `L` and backward substitution with `Uᵀ`
//! (`SolvePlan::solve_lu`). Without pivoting the factorisation exists where every leading
//! minor is regular: `J` is a positive definite `H_el` plus a load part smaller than the
//! stiffness it couples (both scale with U², the load part without the twines' axial
//! stiffness); a pivot that is not a finite nonzero number is refused (the scene then
//! factorises the elastic Hessian's Cholesky instead).

use super::supernodal_factor::{multiply_subtract, update, FactorPlan, FactorWork, Kernel};
use super::supernodal_solve::{FactorScalar, SolvePlan, Supernode};

/// Which of a stored lower-triangle entry's two values lands in which factor: the entry
/// `(i, j)`, `i ≥ j`, of the pattern is below the diagonal of the permuted matrix or above it.
#[derive(Clone, Debug)]
pub struct LuPlan {
    /// Per stored entry (pattern order): whether the permutation puts it above the diagonal.
    transposed: Vec<bool>,
}

impl LuPlan {
    /// The plan of the lower-triangle pattern (`col_ptr`, `row_idx`) under the ordering `inv`
    /// (`inv[old] = new`).
    pub fn new(col_ptr: &[usize], row_idx: &[usize], inv: &[usize]) -> Self {
        let mut transposed = Vec::with_capacity(row_idx.len());
        for j in 0..col_ptr.len() - 1 {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                transposed.push(inv[i] < inv[j]);
            }
        }
        LuPlan { transposed }
    }

    /// Bytes a plan takes for `entries` stored entries.
    pub fn bound_bytes(entries: usize) -> usize {
        entries
    }

    /// Factorises the matrix whose stored lower-triangle entries `(i, j)` (pattern order) are
    /// `lower` and whose transposed entries `(j, i)` are `upper` (the diagonal in both) into
    /// `l` and `u` (`Uᵀ`), the supernodal values of `solve`'s layout; `scratch` as for
    /// [`FactorPlan::factorise`]. `false` at a pivot that is not a finite nonzero number. Its
    /// loops are compiled for the widest vector instructions the processor has (pulp's runtime
    /// dispatch, as the Cholesky factorisation's and the solves').
    pub fn factorise<T: FactorScalar>(
        &self,
        numeric: &FactorPlan,
        solve: &SolvePlan,
        matrix: (&[f64], &[f64]),
        factors: (&mut [T], &mut [T]),
        work: &mut FactorWork,
        scratch: (&mut [T], &mut [T]),
    ) -> bool {
        pulp::Arch::new().dispatch(FactoriseLu {
            plan: self,
            numeric,
            solve,
            matrix,
            factors,
            work,
            scratch,
        })
    }
}

/// The arguments of an LU factorisation, for pulp's dispatch.
struct FactoriseLu<'a, 'b, T> {
    plan: &'a LuPlan,
    numeric: &'a FactorPlan,
    solve: &'a SolvePlan,
    matrix: (&'a [f64], &'a [f64]),
    factors: (&'b mut [T], &'b mut [T]),
    work: &'b mut FactorWork,
    scratch: (&'b mut [T], &'b mut [T]),
}

impl<T: FactorScalar> pulp::WithSimd for FactoriseLu<'_, '_, T> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> bool {
        let FactoriseLu {
            plan,
            numeric,
            solve,
            matrix: (lower, upper),
            factors: (l, u),
            work,
            scratch: (scratch, dense),
        } = self;
        l.fill(T::default());
        u.fill(T::default());
        for (((&p, &t), &lo), &up) in numeric
            .assembly
            .iter()
            .zip(&plan.transposed)
            .zip(lower)
            .zip(upper)
        {
            let (below, above) = if t { (up, lo) } else { (lo, up) };
            l[p as usize] = T::from_f64(below);
            u[p as usize] = T::from_f64(above);
        }
        numeric.left_looking(
            solve,
            work,
            &mut LuKernel {
                l,
                u,
                scratch: (scratch, dense),
            },
        )
    }
}

/// The LU factorisation's kernel: the two factors and the update's scratch.
struct LuKernel<'a, T> {
    l: &'a mut [T],
    u: &'a mut [T],
    scratch: (&'a mut [T], &'a mut [T]),
}

impl<T: FactorScalar> Kernel for LuKernel<'_, T> {
    /// `L_s −= L_d U_d` and `(U_s)ᵀ −= (U_d)ᵀ L_dᵀ`: the Cholesky update twice, each with the
    /// other triangle's multipliers.
    #[inline(always)]
    fn update(
        &mut self,
        solve: &SolvePlan,
        dn: &Supernode,
        position: usize,
        work: &mut FactorWork,
        values: usize,
        (start, w, ld): (usize, usize, usize),
    ) -> usize {
        let (l_before, l_rest) = self.l.split_at_mut(values);
        let (u_before, u_rest) = self.u.split_at_mut(values);
        let (scratch, dense) = (&mut *self.scratch.0, &mut *self.scratch.1);
        let applied = update(
            solve,
            dn,
            position,
            work,
            (l_before, u_before),
            (start, w, ld),
            &mut l_rest[..ld * w],
            (&mut *scratch, &mut *dense),
        );
        update(
            solve,
            dn,
            position,
            work,
            (u_before, l_before),
            (start, w, ld),
            &mut u_rest[..ld * w],
            (scratch, dense),
        );
        applied
    }

    #[inline(always)]
    fn panel(&mut self, values: usize, w: usize, ld: usize) -> bool {
        let end = values + ld * w;
        panel(&mut self.l[values..end], &mut self.u[values..end], w, ld)
    }
}

/// Factorises a supernode's panels in place (`ld` rows, `w` columns, column-major), column by
/// column (Doolittle): column `j` of `L` and of `Uᵀ` less the products of the columns before,
/// the pivot `U_jj` kept in `Uᵀ`, the column of `L` below it divided by it and its diagonal
/// set to 1. `false` at a pivot that is not a finite nonzero number.
#[inline(always)]
fn panel<T: FactorScalar>(l: &mut [T], u: &mut [T], w: usize, ld: usize) -> bool {
    for j in 0..w {
        {
            let (left, right) = l.split_at_mut(j * ld);
            let column = &mut right[j..ld];
            multiply_subtract(
                column,
                j,
                |k| &left[k * ld + j..k * ld + ld],
                |k| u[k * ld + j],
            );
        }
        {
            let (left, right) = u.split_at_mut(j * ld);
            let column = &mut right[j..ld];
            multiply_subtract(
                column,
                j,
                |k| &left[k * ld + j..k * ld + ld],
                |k| l[k * ld + j],
            );
        }
        // Both columns' first entries are the same sum; U's is the pivot.
        let pivot = u[j * ld + j].to_f64();
        if !(pivot != 0.0 && pivot.is_finite()) {
            return false;
        }
        let inverse = T::from_f64(1.0 / pivot);
        let column = &mut l[j * ld + j..(j + 1) * ld];
        column[0] = T::from_f64(1.0);
        for x in &mut column[1..] {
            *x *= inverse;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    //! The LU of non-symmetric matrices on net-like patterns against a dense product.
    use crate::solver::{Precision, SparseCholesky};

    /// The lower-triangle pattern of a `k × k` grid of knots with three unknowns each, every
    /// knot coupled to its four neighbours and one diagonal (a strip of net): wide enough that
    /// the top separators' supernodes take the dense update path.
    fn grid(k: usize) -> (Vec<usize>, Vec<usize>) {
        let knot = |r: usize, c: usize| r * k + c;
        let mut neighbours = vec![Vec::new(); k * k];
        for r in 0..k {
            for c in 0..k {
                for (dr, dc) in [(0, 1), (1, 0), (1, 1)] {
                    if r + dr < k && c + dc < k {
                        let (a, b) = (knot(r, c), knot(r + dr, c + dc));
                        neighbours[a].push(b);
                        neighbours[b].push(a);
                    }
                }
            }
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for a in 0..k * k {
            for ca in 0..3 {
                let j = 3 * a + ca;
                let mut rows: Vec<usize> = (ca..3).map(|cb| 3 * a + cb).collect();
                for &b in neighbours[a].iter().filter(|&&b| b > a) {
                    rows.extend((0..3).map(|cb| 3 * b + cb));
                }
                rows.sort_unstable();
                row_idx.extend(rows.into_iter().filter(|&i| i >= j));
                col_ptr.push(row_idx.len());
            }
        }
        (col_ptr, row_idx)
    }

    /// The largest residual `|A x − b|` of the LU solve of a diagonally dominant
    /// non-symmetric matrix on the pattern, factor kept in `precision`, over `|b|`'s largest.
    fn lu_residual(col_ptr: &[usize], row_idx: &[usize], precision: Precision) -> f64 {
        let n = col_ptr.len() - 1;
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        let mut entries = Vec::new();
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let (lo, up) = if i == j {
                    let d = 40.0 + (j % 5) as f64;
                    (d, d)
                } else {
                    (
                        ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5,
                        ((i * 5 + j * 13) % 7) as f64 / 7.0 - 0.5,
                    )
                };
                lower.push(lo);
                upper.push(up);
                entries.push((i, j));
            }
        }
        let mut lu = SparseCholesky::with_blocks(n, col_ptr, row_idx, 3).expect("analysis");
        lu.set_precision(precision);
        lu.factorise_lu(&lower, &upper).expect("regular pivots");
        assert!(lu.is_lu());
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = b.clone();
        lu.solve_in_place(&mut x);
        let mut ax = vec![0.0; n];
        for (k, &(i, j)) in entries.iter().enumerate() {
            ax[i] += lower[k] * x[j];
            if i != j {
                ax[j] += upper[k] * x[i];
            }
        }
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        ax.iter()
            .zip(&b)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale
    }

    #[test]
    fn solves_non_symmetric_matrices_to_the_rounding_of_their_precision() {
        // Diagonally dominant (≥ 40 against at most 21 × 0.5 off the diagonal a row): a
        // condition number of a few, so the residual is the elimination's rounding alone.
        for k in [3, 12, 20] {
            let (col_ptr, row_idx) = grid(k);
            let double = lu_residual(&col_ptr, &row_idx, Precision::Double);
            assert!(double < 1e-13, "{k}×{k} knots, f64: {double:e}");
            let single = lu_residual(&col_ptr, &row_idx, Precision::Single);
            assert!(single < 1e-5, "{k}×{k} knots, f32: {single:e}");
        }
    }

    #[test]
    fn refuses_a_zero_pivot() {
        // [[0, 1], [1, 0]] is regular but has no LU without pivoting.
        let mut lu = SparseCholesky::new(2, &[0, 2, 3], &[0, 1, 1]).expect("analysis");
        assert!(lu.factorise_lu(&[0.0, 1.0, 0.0], &[0.0, 1.0, 0.0]).is_err());
        assert!(!lu.is_factorised());
    }
}
