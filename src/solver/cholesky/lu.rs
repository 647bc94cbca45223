//! The LU factorisation without pivoting of a non-symmetric matrix on the Cholesky structure
//! of its symmetric pattern (`supernodal_lu.rs`), in the factor's own storage: `L` goes where
//! the Cholesky factor goes, `Uᵀ` in a storage of its own beside it (allocated at the first LU
//! in that precision: the caller counts [`SparseCholesky::lu_bytes_to_allocate`] in its memory
//! check). A solve uses the last factorisation, whichever it is.

use super::super::supernodal_factor::{FactorPlan, FactorWork};
use super::super::supernodal_lu::LuPlan;
use super::super::supernodal_solve::{FactorScalar, SolveBuffers, SolvePlan};
use super::{active, CholeskyError, Factor, SparseCholesky};

/// The upper factor of an LU, in the precision of the factor its `L` shares storage with:
/// `Uᵀ` in the Cholesky layout and its inverse diagonal.
#[derive(Default)]
pub(super) struct Upper {
    plan: Option<LuPlan>,
    double: Option<(Vec<f64>, Vec<f64>)>,
    single: Option<(Vec<f32>, Vec<f32>)>,
    /// Whether the last factorisation is an LU.
    pub active: bool,
}

impl SparseCholesky {
    /// Bytes a [`SparseCholesky::factorise_lu`] allocates, `exact` or not (see
    /// [`SparseCholesky::set_exact`]; the exact factor's own storage is
    /// [`SparseCholesky::exact_bytes_to_allocate`]): the upper factor in that precision and the
    /// plan of which entry goes where, the first time; 0 after (or where no LU can be formed:
    /// a simplicial structure).
    pub fn lu_bytes_to_allocate(&self, exact: bool) -> usize {
        if self.plan.is_none() || self.numeric.is_none() {
            return 0;
        }
        let double = exact || matches!(self.factor, Factor::Double(..));
        let values = self.symbolic.len_val() + self.dim;
        let storage = match (double, &self.upper.double, &self.upper.single) {
            (true, None, _) => values * std::mem::size_of::<f64>(),
            (false, _, None) => values * std::mem::size_of::<f32>(),
            _ => 0,
        };
        let plan = match self.upper.plan {
            None => LuPlan::bound_bytes(self.row_idx.len()),
            Some(_) => 0,
        };
        storage + plan
    }

    /// Bytes the LU's upper factors and plan hold (0 before the first LU).
    pub(super) fn lu_bytes(&self) -> usize {
        let double = self
            .upper
            .double
            .as_ref()
            .map_or(0, |(u, i)| (u.len() + i.len()) * std::mem::size_of::<f64>());
        let single = self
            .upper
            .single
            .as_ref()
            .map_or(0, |(u, i)| (u.len() + i.len()) * std::mem::size_of::<f32>());
        let plan = self
            .upper
            .plan
            .as_ref()
            .map_or(0, |_| LuPlan::bound_bytes(self.row_idx.len()));
        double + single + plan
    }

    /// Whether the last factorisation is an LU.
    pub fn is_lu(&self) -> bool {
        self.factorised && self.upper.active
    }

    /// Factorises `P A Pᵀ = L U` without pivoting, `A` the non-symmetric matrix with this
    /// pattern whose stored lower-triangle entries `(i, j)` are `lower` and whose transposed
    /// entries `(j, i)` are `upper` (pattern order; the diagonal in both), in the factor's
    /// precision (exact: see [`SparseCholesky::set_exact`]). Refused
    /// ([`CholeskyError::NotPositiveDefinite`]) at a pivot that is not a finite nonzero
    /// number, and ([`CholeskyError::BadPattern`]) on a structure codend does not factorise
    /// itself (simplicial).
    pub fn factorise_lu(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), CholeskyError> {
        self.factorised = false;
        self.upper.active = false;
        assert!(
            lower.len() == self.row_idx.len() && upper.len() == self.row_idx.len(),
            "LU values of another pattern"
        );
        self.choose_storage();
        let (Some(plan), Some((numeric, work)), Some(perm)) =
            (&self.plan, &mut self.numeric, self.symbolic.perm())
        else {
            return Err(CholeskyError::BadPattern(
                "an LU needs a supernodal structure".into(),
            ));
        };
        let lu_plan = self
            .upper
            .plan
            .get_or_insert_with(|| LuPlan::new(&self.col_ptr, &self.row_idx, perm.arrays().1));
        let sizes = (self.symbolic.len_val(), self.dim);
        let values = (lower, upper);
        let ok = match active(&mut self.factor, &mut self.exact, self.in_exact) {
            Factor::Double(l, buffers) => {
                let upper = &mut self.upper.double;
                factorise_in(
                    lu_plan,
                    (numeric, plan, work),
                    values,
                    (l, buffers),
                    upper,
                    sizes,
                )
            }
            Factor::Single {
                factor: l, buffers, ..
            } => {
                let upper = &mut self.upper.single;
                factorise_in(
                    lu_plan,
                    (numeric, plan, work),
                    values,
                    (l, buffers),
                    upper,
                    sizes,
                )
            }
        };
        if !ok {
            return Err(CholeskyError::NotPositiveDefinite);
        }
        self.factorised = true;
        self.upper.active = true;
        Ok(())
    }

    /// The LU solve of [`SparseCholesky::solve_columns_in_place`].
    pub(super) fn solve_lu(&mut self, rhs: &mut [f64], columns: usize) {
        let (Some(plan), Some(perm)) = (&self.plan, self.symbolic.perm()) else {
            unreachable!("an LU is formed on a supernodal structure only");
        };
        match active(&mut self.factor, &mut self.exact, self.in_exact) {
            Factor::Double(l, buffers) => {
                let (u, inverse) = self.upper.double.as_ref().expect("formed with the LU");
                buffers.solve_lu(plan, (l, (u, inverse)), perm.arrays(), rhs, columns)
            }
            Factor::Single {
                factor: l, buffers, ..
            } => {
                let (u, inverse) = self.upper.single.as_ref().expect("formed with the LU");
                buffers.solve_lu(plan, (l, (u, inverse)), perm.arrays(), rhs, columns)
            }
        }
    }
}

/// The LU into `l` and the upper factor (allocated the first time: `len` values and `dim`
/// for its inverse diagonal), recorded in the solve's `buffers` (`L`'s inverse diagonal: ones);
/// `false` at a pivot that is not a finite nonzero number.
#[allow(clippy::type_complexity)]
fn factorise_in<T: FactorScalar>(
    lu: &LuPlan,
    (numeric, plan, work): (&FactorPlan, &SolvePlan, &mut FactorWork),
    values: (&[f64], &[f64]),
    (l, buffers): (&mut [T], &mut SolveBuffers<T>),
    upper: &mut Option<(Vec<T>, Vec<T>)>,
    (len, dim): (usize, usize),
) -> bool {
    let (u, inverse) =
        upper.get_or_insert_with(|| (vec![T::default(); len], vec![T::default(); dim]));
    if !lu.factorise(numeric, plan, values, (l, u), work, buffers.lu_scratch()) {
        return false;
    }
    buffers.factorised(plan, l);
    plan.inverse_diagonal(u, inverse);
    true
}
