//! Restarted flexible GMRES for several right-hand sides of one system, in lockstep: each
//! column runs its own GMRES (its own Krylov basis, Hessenberg matrix and rotations, the same
//! iterates as [`super::Gmres`] would give it alone up to the preconditioner's rounding), but
//! the preconditioner is applied to the current vectors of all columns still running at once
//! ([`BlockOperator::precondition_columns`]). With a sparse Cholesky factor as preconditioner
//! that is one pass over the factor for every column, and the triangular solves are
//! memory-bound: the derivatives of the outputs with respect to the six inputs
//! (`scene/sensitivity.rs`) pay little more than one column's passes.
//!
//! The same stopping test as [`super::Gmres`]: `‖b_j − A x_j‖₂ ≤ rtol ‖b_j‖₂` per column.

use super::gmres::{add_correction, rotate_column};
use super::{dot, norm};

/// The operator and a preconditioner that takes several vectors at once.
pub trait BlockOperator {
    /// `out = A v` (one column).
    fn apply(&mut self, v: &[f64], out: &mut [f64]);
    /// `v_j ← M⁻¹ v_j` for the `columns` vectors stored one after the other in `v`.
    fn precondition_columns(&mut self, v: &mut [f64], columns: usize);
}

/// Outcome of a lockstep solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockReport {
    /// Products with `A` over all columns.
    pub products: usize,
    /// Preconditioner passes (each over every column still running).
    pub passes: usize,
    /// The largest `‖b_j − A x_j‖₂ / ‖b_j‖₂` reached (GMRES's own estimates).
    pub worst_relative_residual: f64,
    /// Whether every column met the test.
    pub converged: bool,
}

/// One column's GMRES state.
struct Lane {
    basis: Vec<Vec<f64>>,
    preconditioned: Vec<Vec<f64>>,
    /// Column-major `(restart + 1) × restart`.
    hessenberg: Vec<f64>,
    cosines: Vec<f64>,
    sines: Vec<f64>,
    rhs: Vec<f64>,
    /// Krylov vectors of the current cycle.
    k: usize,
    b_norm: f64,
    relative: f64,
    products: usize,
    done: bool,
    converged: bool,
}

/// Workspace of lockstep GMRES(m) for up to `columns` right-hand sides of one dimension.
pub struct BlockGmres {
    dim: usize,
    restart: usize,
    lanes: Vec<Lane>,
    /// The block handed to the preconditioner, column after column.
    block: Vec<f64>,
    /// Scratch: the columns still running in the current pass.
    running: Vec<usize>,
    work: Vec<f64>,
}

impl BlockGmres {
    /// Workspace for `columns` right-hand sides of `dim` unknowns, `restart` Krylov vectors per
    /// cycle: `columns × (2 restart + 2) + 1` vectors of `dim`.
    pub fn new(dim: usize, columns: usize, restart: usize) -> Self {
        let restart = restart.max(1);
        let lanes = (0..columns)
            .map(|_| Lane {
                basis: vec![vec![0.0; dim]; restart + 1],
                preconditioned: vec![vec![0.0; dim]; restart],
                hessenberg: vec![0.0; (restart + 1) * restart],
                cosines: vec![0.0; restart],
                sines: vec![0.0; restart],
                rhs: vec![0.0; restart + 1],
                k: 0,
                b_norm: 0.0,
                relative: 0.0,
                products: 0,
                done: false,
                converged: false,
            })
            .collect();
        BlockGmres {
            dim,
            restart,
            lanes,
            block: vec![0.0; dim * columns],
            running: Vec::with_capacity(columns),
            work: vec![0.0; dim],
        }
    }

    /// Bytes of the workspace [`BlockGmres::new`] allocates for these sizes (saturating).
    pub fn bytes_for(dim: usize, columns: usize, restart: usize) -> u64 {
        let restart = restart.max(1) as u64;
        let vectors = (columns as u64)
            .saturating_mul(2 * restart + 2)
            .saturating_add(1);
        let small = (columns as u64).saturating_mul((restart + 1) * restart + 4 * restart + 1);
        vectors
            .saturating_mul(dim as u64)
            .saturating_add(small)
            .saturating_mul(8)
    }

    /// Bytes of this workspace (see [`BlockGmres::bytes_for`]).
    pub fn bytes(&self) -> u64 {
        Self::bytes_for(self.dim, self.lanes.len(), self.restart)
    }

    /// Right-hand sides at most.
    pub fn columns(&self) -> usize {
        self.lanes.len()
    }

    /// Solves `A x_j = b_j` from `x_j = 0` for the `b.len() / dim` columns of `b` (one after
    /// the other; at most [`BlockGmres::columns`]) to `‖b_j − A x_j‖₂ ≤ rtol ‖b_j‖₂`, at most
    /// `max_products` products per column. `x` (same layout) holds each column's best iterate
    /// on return, converged or not.
    ///
    /// # Panics
    /// If `b` and `x` are not the same whole number of columns, at most the workspace's.
    pub fn solve<A: BlockOperator>(
        &mut self,
        a: &mut A,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        max_products: usize,
    ) -> BlockReport {
        let n = self.dim;
        let columns = b.len() / n.max(1);
        assert!(
            b.len() == columns * n && x.len() == b.len() && columns <= self.lanes.len(),
            "{} and {} values for {} columns of {n}",
            b.len(),
            x.len(),
            self.lanes.len()
        );
        x.iter_mut().for_each(|v| *v = 0.0);
        let mut report = BlockReport {
            products: 0,
            passes: 0,
            worst_relative_residual: 0.0,
            converged: true,
        };
        for (j, lane) in self.lanes[..columns].iter_mut().enumerate() {
            let bj = &b[j * n..(j + 1) * n];
            lane.b_norm = norm(bj);
            lane.products = 0;
            lane.relative = 0.0;
            lane.converged = true;
            lane.done = lane.b_norm == 0.0;
            if !lane.done {
                lane.basis[0].copy_from_slice(bj);
                lane.start_cycle(rtol, max_products);
            }
        }
        let m = self.restart;
        loop {
            // The current vector of every running column, preconditioned in one pass.
            let lanes = &self.lanes;
            self.running.clear();
            self.running
                .extend((0..columns).filter(|&j| !lanes[j].done));
            if self.running.is_empty() {
                break;
            }
            for (slot, &j) in self.running.iter().enumerate() {
                let lane = &self.lanes[j];
                self.block[slot * n..(slot + 1) * n].copy_from_slice(&lane.basis[lane.k]);
            }
            let count = self.running.len();
            a.precondition_columns(&mut self.block[..count * n], count);
            report.passes += 1;
            for (slot, &j) in self.running.iter().enumerate() {
                let lane = &mut self.lanes[j];
                let k = lane.k;
                lane.preconditioned[k].copy_from_slice(&self.block[slot * n..(slot + 1) * n]);
                a.apply(&lane.preconditioned[k], &mut self.work);
                lane.products += 1;
                report.products += 1;
                let next = lane.arnoldi(&mut self.work, m);
                let cycle_over = lane.k == m || lane.relative <= rtol || next == 0.0;
                let out_of_products = lane.products >= max_products;
                if cycle_over || out_of_products {
                    lane.update_iterate(&mut x[j * n..(j + 1) * n]);
                    if lane.relative <= rtol {
                        lane.done = true;
                    } else if out_of_products {
                        lane.done = true;
                        lane.converged = false;
                    } else {
                        // Restart from the true residual b − A x.
                        a.apply(&x[j * n..(j + 1) * n], &mut self.work);
                        lane.products += 1;
                        report.products += 1;
                        let bj = &b[j * n..(j + 1) * n];
                        for ((v, bi), w) in lane.basis[0].iter_mut().zip(bj).zip(&self.work) {
                            *v = bi - w;
                        }
                        lane.start_cycle(rtol, max_products);
                    }
                }
            }
        }
        for lane in &self.lanes[..columns] {
            report.converged &= lane.converged;
            report.worst_relative_residual = report.worst_relative_residual.max(lane.relative);
        }
        report
    }
}

impl Lane {
    /// Starts a cycle from the residual in `basis[0]`; ends the column if it already meets
    /// the test or has no products left.
    fn start_cycle(&mut self, rtol: f64, max_products: usize) {
        let beta = norm(&self.basis[0]);
        self.relative = beta / self.b_norm;
        self.k = 0;
        if self.relative <= rtol {
            self.done = true;
            return;
        }
        if self.products >= max_products || !beta.is_finite() {
            self.done = true;
            self.converged = false;
            return;
        }
        self.basis[0].iter_mut().for_each(|v| *v /= beta);
        self.rhs.iter_mut().for_each(|v| *v = 0.0);
        self.rhs[0] = beta;
    }

    /// Orthogonalises `w = A z_k` against the basis, stores the new basis vector and the
    /// rotated Hessenberg column, advances `k`; returns the new vector's norm before scaling.
    fn arnoldi(&mut self, w: &mut [f64], m: usize) -> f64 {
        let k = self.k;
        let h = |i: usize, j: usize| i + j * (m + 1);
        for i in 0..=k {
            let hik = dot(w, &self.basis[i]);
            self.hessenberg[h(i, k)] = hik;
            for (wi, v) in w.iter_mut().zip(&self.basis[i]) {
                *wi -= hik * v;
            }
        }
        let next = norm(w);
        self.hessenberg[h(k + 1, k)] = next;
        if next > 0.0 {
            for (v, wi) in self.basis[k + 1].iter_mut().zip(w.iter()) {
                *v = wi / next;
            }
        }
        rotate_column(
            &mut self.hessenberg,
            &mut self.cosines,
            &mut self.sines,
            &mut self.rhs,
            k,
        );
        self.k = k + 1;
        self.relative = self.rhs[k + 1].abs() / self.b_norm;
        next
    }

    /// `x += Z y` with `y = H⁻¹ g` of the cycle so far (upper triangular `k × k`).
    fn update_iterate(&mut self, x: &mut [f64]) {
        add_correction(&self.hessenberg, &self.rhs, &self.preconditioned, self.k, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{Gmres, LinearOperator};

    /// A non-symmetric tridiagonal matrix with a Jacobi preconditioner; counts its passes.
    struct Tridiagonal {
        n: usize,
        passes: usize,
    }

    impl Tridiagonal {
        fn product(&self, v: &[f64], out: &mut [f64]) {
            for i in 0..self.n {
                let left = if i > 0 { v[i - 1] } else { 0.0 };
                let right = if i + 1 < self.n { v[i + 1] } else { 0.0 };
                out[i] = 4.0 * v[i] - 1.5 * left - 0.5 * right;
            }
        }
    }

    impl BlockOperator for Tridiagonal {
        fn apply(&mut self, v: &[f64], out: &mut [f64]) {
            self.product(v, out)
        }
        fn precondition_columns(&mut self, v: &mut [f64], columns: usize) {
            assert_eq!(v.len(), columns * self.n);
            self.passes += 1;
            v.iter_mut().for_each(|x| *x /= 4.0);
        }
    }

    impl LinearOperator for Tridiagonal {
        fn apply(&mut self, v: &[f64], out: &mut [f64]) {
            self.product(v, out)
        }
        fn precondition(&mut self, v: &mut [f64]) {
            v.iter_mut().for_each(|x| *x /= 4.0);
        }
    }

    fn column(n: usize, seed: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (((i + 3) * (seed + 7) * 2_654_435_761) % 1000) as f64 / 500.0 - 1.0)
            .collect()
    }

    #[test]
    fn each_column_solves_its_own_system_through_restarts() {
        let n = 60;
        let mut a = Tridiagonal { n, passes: 0 };
        // Columns 0 and 2 nonzero, column 1 zero (solved by x = 0 without a product).
        let mut b = column(n, 1);
        b.extend(vec![0.0; n]);
        b.extend(column(n, 5));
        let mut x = vec![1.0; 3 * n];
        let mut gmres = BlockGmres::new(n, 4, 5);
        let report = gmres.solve(&mut a, &b, &mut x, 1e-12, 400);
        assert!(report.converged, "{report:?}");
        let mut ax = vec![0.0; n];
        for j in 0..3 {
            let (bj, xj) = (&b[j * n..(j + 1) * n], &x[j * n..(j + 1) * n]);
            a.product(xj, &mut ax);
            let r: f64 = ax
                .iter()
                .zip(bj)
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f64>()
                .sqrt();
            // GMRES's own estimate is the true residual up to rounding of the restarts.
            assert!(r <= 1e-11 * norm(bj).max(1.0), "column {j}: residual {r}");
        }
        assert!(x[n..2 * n].iter().all(|&v| v == 0.0));
        // One pass serves every running column: fewer passes than products.
        assert!(
            a.passes < report.products,
            "{} passes, {report:?}",
            a.passes
        );
    }

    #[test]
    fn a_column_gets_the_iterates_of_gmres_alone() {
        let n = 40;
        let b = column(n, 3);
        let mut a = Tridiagonal { n, passes: 0 };
        let mut single = vec![0.0; n];
        let alone = Gmres::new(n, 6).solve(&mut a, &b, &mut single, 1e-10, 100);
        let mut x = vec![0.0; n];
        let report = BlockGmres::new(n, 1, 6).solve(&mut a, &b, &mut x, 1e-10, 100);
        assert_eq!(report.products, alone.products);
        // The same arithmetic in the same order.
        assert_eq!(x, single);
    }

    #[test]
    fn a_column_out_of_products_is_reported_unconverged() {
        let n = 60;
        let b = column(n, 2);
        let mut a = Tridiagonal { n, passes: 0 };
        let mut x = vec![0.0; n];
        let report = BlockGmres::new(n, 1, 5).solve(&mut a, &b, &mut x, 1e-14, 3);
        assert!(!report.converged);
        assert!(report.worst_relative_residual > 1e-14);
    }
}
