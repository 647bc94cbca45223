//! The triangular-solve pair `L Lᵀ x = b` on faer's supernodal factor, written for the sizes
//! of a net's Hessian: thousands of supernodes of a few to a few dozen columns each.
//!
//! faer's own solve dispatches a dense triangular solve and a matrix product per supernode,
//! whose fixed cost dominates at these sizes (the single-precision solve on the paper net's
//! half took as long as the double one: not memory-bound). Here each supernode is two plain
//! loops over its column-major block — the diagonal triangle, then the rows below it through
//! a gathered buffer — and the factor is read once per pass for all right-hand sides.
//!
//! The layout is faer 0.24's (`SymbolicSupernodalCholesky`): supernode `s` holds columns
//! `begin[s]..begin[s+1]` as one column-major block of `ncols + pattern.len()` rows starting at
//! `col_ptr_for_val[s]`, the diagonal triangle on top and the rows of `pattern` (global
//! indices, not those of the diagonal block) below.

use super::supernodal_factor::{FactorPlan, FactorWork};
use faer::dyn_stack::MemStack;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use std::ops::{Add, Mul, Sub};

/// The scalar of a factor: f32 (a preconditioner) or f64.
pub trait FactorScalar:
    Copy
    + Default
    + Add<Output = Self>
    + Mul<Output = Self>
    + Sub<Output = Self>
    + faer::traits::ComplexField
{
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl FactorScalar for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl FactorScalar for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// One supernode: its first column, width, where its block starts among the values, and its
/// rows below the diagonal block (a range of [`SolvePlan::rows`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Supernode {
    pub(super) start: u32,
    pub(super) ncols: u32,
    pub(super) values: usize,
    pub(super) rows_start: u32,
    pub(super) rows_len: u32,
}

/// What a solve in one precision keeps: the right-hand sides in the factor's order, the
/// gather scratch, and the factor's inverse diagonal (set by each factorisation). Empty
/// without a plan.
#[derive(Clone, Debug, Default)]
pub struct SolveBuffers<T> {
    permuted: Vec<T>,
    scratch: Vec<T>,
    inverse: Vec<T>,
    /// The numeric factorisation's dense update of a wide supernode
    /// ([`SolvePlan::dense_len`] values).
    dense: Vec<T>,
}

impl<T: FactorScalar> SolveBuffers<T> {
    /// Buffers for `columns` right-hand sides of dimension `dim` under `plan`.
    pub fn new(plan: Option<&SolvePlan>, dim: usize, columns: usize) -> Self {
        match plan {
            Some(plan) => SolveBuffers {
                permuted: vec![T::default(); dim * columns],
                scratch: vec![T::default(); plan.scratch_len(columns)],
                inverse: vec![T::default(); dim],
                dense: vec![T::default(); plan.dense_len()],
            },
            None => SolveBuffers::default(),
        }
    }

    /// Bytes a plan's buffers take (an upper bound before the plan exists: the scratch is at
    /// most `dim` rows a column), with `dense` values of the dense update.
    pub fn bound_bytes(dim: usize, columns: usize, dense: usize) -> usize {
        (2 * dim * columns + dim + dense) * std::mem::size_of::<T>()
    }

    /// Records a new factorisation (its inverse diagonal).
    pub fn factorised(&mut self, plan: &SolvePlan, factor: &[T]) {
        plan.inverse_diagonal(factor, &mut self.inverse);
    }

    /// Factorises the matrix with these `values` (pattern order) into `factor` by codend's own
    /// numeric factorisation (`supernodal_factor.rs`, the scratch borrowed from the solve's)
    /// and records it; `false` where the matrix is not numerically positive definite.
    pub fn factorise(
        &mut self,
        plan: &SolvePlan,
        numeric: &FactorPlan,
        work: &mut FactorWork,
        values: &[f64],
        factor: &mut [T],
        stack: &mut MemStack,
    ) -> bool {
        let ok = numeric.factorise(
            plan,
            values,
            factor,
            work,
            (&mut self.scratch, &mut self.dense),
            stack,
        );
        if ok {
            self.factorised(plan, factor);
        }
        ok
    }

    /// The scratch and dense update buffers, for an LU factorisation (`supernodal_lu.rs`).
    pub fn lu_scratch(&mut self) -> (&mut [T], &mut [T]) {
        (&mut self.scratch, &mut self.dense)
    }

    /// As [`SolveBuffers::solve`] for an LU: `L` (this buffer's inverse diagonal: ones) and
    /// `Uᵀ` with its inverse diagonal.
    pub fn solve_lu(
        &mut self,
        plan: &SolvePlan,
        (lower, (upper, inverse)): (&[T], (&[T], &[T])),
        perm: (&[usize], &[usize]),
        rhs: &mut [f64],
        columns: usize,
    ) {
        self.permuted_solve(perm, rhs, columns, |x, ones, scratch| {
            plan.solve_lu((lower, ones), (upper, inverse), x, columns, scratch)
        });
    }

    /// `rhs ← A⁻¹ rhs` for `columns` right-hand sides (column-major): permuted into the
    /// factor's order (`x_i = b_{fwd_i}`) and precision, solved, and back (`b_i = x_{inv_i}`).
    pub fn solve(
        &mut self,
        plan: &SolvePlan,
        factor: &[T],
        perm: (&[usize], &[usize]),
        rhs: &mut [f64],
        columns: usize,
    ) {
        self.permuted_solve(perm, rhs, columns, |x, inverse, scratch| {
            plan.solve(factor, inverse, x, columns, scratch)
        });
    }

    /// `solve(x, inverse, scratch)` on the right-hand sides permuted into the factor's order
    /// (`x_i = b_{fwd_i}`) and precision, and back (`b_i = x_{inv_i}`).
    fn permuted_solve(
        &mut self,
        (fwd, inv): (&[usize], &[usize]),
        rhs: &mut [f64],
        columns: usize,
        solve: impl FnOnce(&mut [T], &[T], &mut [T]),
    ) {
        let n = fwd.len();
        let permuted = &mut self.permuted[..n * columns];
        for (b, x) in rhs.chunks_exact(n).zip(permuted.chunks_exact_mut(n)) {
            for (xi, &f) in x.iter_mut().zip(fwd) {
                *xi = T::from_f64(b[f]);
            }
        }
        solve(permuted, &self.inverse, &mut self.scratch);
        for (b, x) in rhs.chunks_exact_mut(n).zip(permuted.chunks_exact(n)) {
            for (bi, &i) in b.iter_mut().zip(inv) {
                *bi = x[i].to_f64();
            }
        }
    }
}

/// What a solve reads of one supernode: its first column and width, its block's leading
/// dimension (`w` + rows below), the block, its rows below, its inverse diagonal.
#[derive(Clone, Copy)]
struct View<'a, T> {
    start: usize,
    w: usize,
    ld: usize,
    block: &'a [T],
    rows: &'a [u32],
    inv: &'a [T],
}

impl Supernode {
    /// Its rows below the diagonal block, of the plan's `rows`.
    #[inline(always)]
    pub(super) fn rows<'a>(&self, rows: &'a [u32]) -> &'a [u32] {
        let start = self.rows_start as usize;
        &rows[start..start + self.rows_len as usize]
    }

    #[inline(always)]
    fn view<'a, T>(&self, rows: &'a [u32], factor: &'a [T], inverse: &'a [T]) -> View<'a, T> {
        let (start, w, m) = (
            self.start as usize,
            self.ncols as usize,
            self.rows_len as usize,
        );
        let ld = w + m;
        View {
            start,
            w,
            ld,
            block: &factor[self.values..self.values + ld * w],
            rows: self.rows(rows),
            inv: &inverse[start..start + w],
        }
    }
}

/// The supernodes' structure in the compact form the solves read.
#[derive(Clone, Debug, Default)]
pub struct SolvePlan {
    pub(super) supernodes: Vec<Supernode>,
    /// The rows below the diagonal blocks, supernode after supernode (factor order).
    pub(super) rows: Vec<u32>,
    /// Largest count of rows below a diagonal block (the gather buffer's size per column).
    pub(super) widest: usize,
    /// See [`SolvePlan::dense_len`].
    dense_len: usize,
}

impl SolvePlan {
    /// The plan of a supernodal symbolic factorisation, or `None` where an index does not
    /// fit in 32 bits (no net the memory limit admits comes near).
    pub fn new(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let n = symbolic.n_supernodes();
        let begin = symbolic.supernode_begin();
        let end = symbolic.supernode_end();
        let values = symbolic.col_ptr_for_val();
        let mut plan = SolvePlan {
            supernodes: Vec::with_capacity(n),
            rows: Vec::new(),
            widest: 0,
            dense_len: dense_len(symbolic),
        };
        for s in 0..n {
            let pattern = symbolic.supernode(s).pattern();
            let rows_start = u32::try_from(plan.rows.len()).ok()?;
            for &i in pattern {
                plan.rows.push(u32::try_from(i).ok()?);
            }
            plan.widest = plan.widest.max(pattern.len());
            plan.supernodes.push(Supernode {
                start: u32::try_from(begin[s]).ok()?,
                ncols: u32::try_from(end[s] - begin[s]).ok()?,
                values: values[s],
                rows_start,
                rows_len: u32::try_from(pattern.len()).ok()?,
            });
        }
        Some(plan)
    }

    /// Values of the numeric factorisation's dense update: the rows below a descendant times
    /// the columns of its target (see [`dense_len`]).
    pub fn dense_len(&self) -> usize {
        self.dense_len
    }

    /// Scratch values a solve of `columns` right-hand sides needs.
    pub fn scratch_len(&self, columns: usize) -> usize {
        self.widest * columns
    }

    /// `inverse[i] = 1 / L_ii` of a factor: what the solves multiply by (a division's
    /// latency would otherwise sit on the triangle's chain). `inverse` has `n` values.
    pub fn inverse_diagonal<T: FactorScalar>(&self, factor: &[T], inverse: &mut [T]) {
        for s in &self.supernodes {
            let (start, w) = (s.start as usize, s.ncols as usize);
            let ld = w + s.rows_len as usize;
            for j in 0..w {
                inverse[start + j] = T::from_f64(1.0 / factor[s.values + j * ld + j].to_f64());
            }
        }
    }

    /// Solves `L Lᵀ X = B` in place: `x` holds `columns` right-hand sides of `n` values each,
    /// column-major, already in the factor's (permuted) order; `factor` is the supernodal
    /// values and `inverse` its [`SolvePlan::inverse_diagonal`]; `scratch` has at least
    /// [`SolvePlan::scratch_len`] values. Runs with the widest vector instructions the
    /// processor has (pulp's runtime dispatch, as faer's own kernels).
    pub fn solve<T: FactorScalar>(
        &self,
        factor: &[T],
        inverse: &[T],
        x: &mut [T],
        columns: usize,
        scratch: &mut [T],
    ) {
        pulp::Arch::new().dispatch(Solve {
            plan: self,
            forward: (factor, inverse),
            backward: (factor, inverse),
            x,
            columns,
            scratch,
        })
    }

    /// Solves `L U X = B` in place for an LU factorisation on this structure
    /// (`supernodal_lu.rs`): `lower` holds `L` (unit diagonal; `ones` is `n` ones), `upper`
    /// holds `Uᵀ` in the same layout and `inverse` its [`SolvePlan::inverse_diagonal`];
    /// otherwise as [`SolvePlan::solve`].
    pub fn solve_lu<T: FactorScalar>(
        &self,
        (lower, ones): (&[T], &[T]),
        (upper, inverse): (&[T], &[T]),
        x: &mut [T],
        columns: usize,
        scratch: &mut [T],
    ) {
        pulp::Arch::new().dispatch(Solve {
            plan: self,
            forward: (lower, ones),
            backward: (upper, inverse),
            x,
            columns,
            scratch,
        })
    }
}

/// Values of the numeric factorisation's dense update under `symbolic`: the most rows below
/// a diagonal block times the widest supernode (an update has at most the rows of its
/// descendant and the columns of its target).
pub fn dense_len(symbolic: &SymbolicSupernodalCholesky<usize>) -> usize {
    let (begin, end) = (symbolic.supernode_begin(), symbolic.supernode_end());
    let (mut rows, mut width) = (0, 0);
    for s in 0..symbolic.n_supernodes() {
        rows = rows.max(symbolic.supernode(s).pattern().len());
        width = width.max(end[s] - begin[s]);
    }
    rows.saturating_mul(width)
}

/// The widest supernode's columns under `symbolic`.
pub fn widest_supernode(symbolic: &SymbolicSupernodalCholesky<usize>) -> usize {
    let (begin, end) = (symbolic.supernode_begin(), symbolic.supernode_end());
    (0..symbolic.n_supernodes())
        .map(|s| end[s] - begin[s])
        .max()
        .unwrap_or(0)
}

/// The arguments of a solve, for pulp's dispatch.
struct Solve<'a, T> {
    plan: &'a SolvePlan,
    /// The factor and inverse diagonal of the forward substitution, and of the backward one
    /// (the same for a Cholesky factor; `L` with ones and `Uᵀ` for an LU).
    forward: (&'a [T], &'a [T]),
    backward: (&'a [T], &'a [T]),
    x: &'a mut [T],
    columns: usize,
    scratch: &'a mut [T],
}

impl<T: FactorScalar> pulp::WithSimd for Solve<'_, T> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Solve {
            plan,
            forward,
            backward,
            x,
            columns,
            scratch,
        } = self;
        debug_assert!(
            x.len() == forward.1.len() * columns && scratch.len() >= plan.scratch_len(columns)
        );
        // Forward: L y = b, supernode by supernode; then backward: Lᵀ x = y, in reverse.
        for s in &plan.supernodes {
            s.view(&plan.rows, forward.0, forward.1)
                .forward(x, columns, scratch);
        }
        for s in plan.supernodes.iter().rev() {
            s.view(&plan.rows, backward.0, backward.1)
                .backward(x, columns, scratch);
        }
    }
}

impl<T: FactorScalar> View<'_, T> {
    /// The forward substitution of one supernode, for every column.
    #[inline(always)]
    fn forward(&self, x: &mut [T], columns: usize, scratch: &mut [T]) {
        let (start, w, ld, block, rows, inv) =
            (self.start, self.w, self.ld, self.block, self.rows, self.inv);
        let (n, m) = (x.len() / columns, rows.len());
        for c in 0..columns {
            let xc = &mut x[c * n..(c + 1) * n];
            let top = &mut xc[start..start + w];
            for j in 0..w {
                let col = &block[j * ld..j * ld + w];
                let xj = top[j] * inv[j];
                top[j] = xj;
                for (t, &l) in top[j + 1..].iter_mut().zip(&col[j + 1..]) {
                    *t -= l * xj;
                }
            }
            let below = &mut scratch[c * m..(c + 1) * m];
            below_product(block, ld, w, top, below);
            for (&i, &b) in rows.iter().zip(below.iter()) {
                let xi = &mut xc[i as usize];
                *xi -= b;
            }
        }
    }

    /// The back substitution of one supernode, for every column.
    #[inline(always)]
    fn backward(&self, x: &mut [T], columns: usize, scratch: &mut [T]) {
        let (start, w, ld, block, rows, inv) =
            (self.start, self.w, self.ld, self.block, self.rows, self.inv);
        let (n, m) = (x.len() / columns, rows.len());
        for c in 0..columns {
            let xc = &mut x[c * n..(c + 1) * n];
            let gathered = &mut scratch[c * m..(c + 1) * m];
            for (g, &i) in gathered.iter_mut().zip(rows) {
                *g = xc[i as usize];
            }
            let top = &mut xc[start..start + w];
            below_transpose_product(block, ld, w, gathered, top);
            for j in (0..w).rev() {
                let col = &block[j * ld..j * ld + w];
                let sum = dot(&col[j + 1..], &top[j + 1..]);
                top[j] = (top[j] - sum) * inv[j];
            }
        }
    }
}

/// `below = B top`, B the rows under the diagonal block (column `j` at `block[j·ld + w..]`),
/// four columns at a time (one pass over `below` for four of them).
#[inline(always)]
fn below_product<T: FactorScalar>(block: &[T], ld: usize, w: usize, top: &[T], below: &mut [T]) {
    let m = below.len();
    below.iter_mut().for_each(|v| *v = T::default());
    let col = |j: usize| &block[j * ld + w..j * ld + w + m];
    let mut j = 0;
    while j + 4 <= w {
        let (c0, c1, c2, c3) = (col(j), col(j + 1), col(j + 2), col(j + 3));
        let (t0, t1, t2, t3) = (top[j], top[j + 1], top[j + 2], top[j + 3]);
        for ((((b, &a0), &a1), &a2), &a3) in below.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *b += (a0 * t0 + a1 * t1) + (a2 * t2 + a3 * t3);
        }
        j += 4;
    }
    while j < w {
        let (c0, t0) = (col(j), top[j]);
        for (b, &a0) in below.iter_mut().zip(c0) {
            *b += a0 * t0;
        }
        j += 1;
    }
}

/// `top −= Bᵀ gathered` (B as in [`below_product`]), four columns' dot products at a time
/// (one pass over `gathered` for four of them).
#[inline(always)]
fn below_transpose_product<T: FactorScalar>(
    block: &[T],
    ld: usize,
    w: usize,
    gathered: &[T],
    top: &mut [T],
) {
    let m = gathered.len();
    let col = |j: usize| &block[j * ld + w..j * ld + w + m];
    let mut j = 0;
    while j + 4 <= w {
        let (c0, c1, c2, c3) = (col(j), col(j + 1), col(j + 2), col(j + 3));
        let mut acc = [[T::default(); 8]; 4];
        let whole = m / 8 * 8;
        for k in (0..whole).step_by(8) {
            let g = &gathered[k..k + 8];
            let (a0, a1, a2, a3) = (&c0[k..k + 8], &c1[k..k + 8], &c2[k..k + 8], &c3[k..k + 8]);
            for l in 0..8 {
                acc[0][l] += a0[l] * g[l];
                acc[1][l] += a1[l] * g[l];
                acc[2][l] += a2[l] * g[l];
                acc[3][l] += a3[l] * g[l];
            }
        }
        let mut sums = acc.map(|a| lanes_sum(&a));
        for k in whole..m {
            let g = gathered[k];
            sums[0] += c0[k] * g;
            sums[1] += c1[k] * g;
            sums[2] += c2[k] * g;
            sums[3] += c3[k] * g;
        }
        for (t, s) in top[j..j + 4].iter_mut().zip(sums) {
            *t -= s;
        }
        j += 4;
    }
    while j < w {
        top[j] -= dot(col(j), gathered);
        j += 1;
    }
}

/// The sum of eight partial sums, pairwise.
#[inline(always)]
fn lanes_sum<T: FactorScalar>(a: &[T; 8]) -> T {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

/// `Σ a_i b_i` in eight interleaved partial sums (so the compiler may vectorise the
/// reduction, which a single running sum forbids it to reorder).
#[inline(always)]
fn dot<T: FactorScalar>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::default(); 8];
    let (a8, a_rest) = a.split_at(a.len() / 8 * 8);
    let (b8, b_rest) = b.split_at(a8.len());
    for (ca, cb) in a8.chunks_exact(8).zip(b8.chunks_exact(8)) {
        for l in 0..8 {
            acc[l] += ca[l] * cb[l];
        }
    }
    let mut sum = T::default();
    for (&x, &y) in a_rest.iter().zip(b_rest) {
        sum += x * y;
    }
    sum + lanes_sum(&acc)
}
