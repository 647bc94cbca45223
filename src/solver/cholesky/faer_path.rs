//! faer's own numeric factorisation and solve on the same storage: what codend's own
//! (`supernodal_factor.rs`, `supernodal_solve.rs`) are measured and checked against, and what
//! a simplicial structure always takes.

use super::{active, CholeskyError, Factor, SparseCholesky};
use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::LltRef;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

impl SparseCholesky {
    /// As [`SparseCholesky::factorise`], by faer's own numeric factorisation (what codend's
    /// is measured and checked against, and what a simplicial structure always takes).
    pub fn factorise_by_faer(&mut self, values: &[f64]) -> Result<(), CholeskyError> {
        self.factorised = false;
        self.choose_storage();
        let pattern = SymbolicSparseColMatRef::new_checked(
            self.dim,
            self.dim,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let stack = MemStack::new(&mut self.workspace);
        let ok = match active(&mut self.factor, &mut self.exact, self.in_exact) {
            Factor::Double(factor, _) => self
                .symbolic
                .factorize_numeric_llt(
                    factor,
                    SparseColMatRef::new(pattern, values),
                    Side::Lower,
                    LltRegularization::default(),
                    Par::Seq,
                    stack,
                    Default::default(),
                )
                .is_ok(),
            Factor::Single { factor, matrix, .. } => {
                for (m, v) in matrix.iter_mut().zip(values) {
                    *m = *v as f32;
                }
                self.symbolic
                    .factorize_numeric_llt(
                        factor,
                        SparseColMatRef::new(pattern, matrix),
                        Side::Lower,
                        LltRegularization::default(),
                        Par::Seq,
                        stack,
                        Default::default(),
                    )
                    .is_ok()
            }
        };
        if !ok {
            return Err(CholeskyError::NotPositiveDefinite);
        }
        if let Some(plan) = &self.plan {
            match active(&mut self.factor, &mut self.exact, self.in_exact) {
                Factor::Double(factor, buffers) => buffers.factorised(plan, factor),
                Factor::Single {
                    factor, buffers, ..
                } => buffers.factorised(plan, factor),
            }
        }
        self.factorised = true;
        Ok(())
    }

    /// As [`SparseCholesky::solve_columns_in_place`], by faer's own solve (what a supernodal
    /// factor's solve is measured and checked against; a simplicial one always takes it).
    pub fn solve_columns_by_faer(&mut self, rhs: &mut [f64], columns: usize) {
        self.check_solve(rhs, columns);
        self.faer_solve(rhs, columns);
    }

    /// faer's solve, the contract checked.
    pub(super) fn faer_solve(&mut self, rhs: &mut [f64], columns: usize) {
        let stack = MemStack::new(&mut self.workspace);
        match active(&mut self.factor, &mut self.exact, self.in_exact) {
            Factor::Double(factor, _) => LltRef::<'_, usize, f64>::new(&self.symbolic, factor)
                .solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(rhs, self.dim, columns),
                    Par::Seq,
                    stack,
                ),
            Factor::Single {
                factor,
                rhs: single,
                ..
            } => {
                let single = &mut single[..rhs.len()];
                for (s, r) in single.iter_mut().zip(rhs.iter()) {
                    *s = *r as f32;
                }
                LltRef::<'_, usize, f32>::new(&self.symbolic, factor).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(single, self.dim, columns),
                    Par::Seq,
                    stack,
                );
                for (r, s) in rhs.iter_mut().zip(single.iter()) {
                    *r = *s as f64;
                }
            }
        }
    }
}
