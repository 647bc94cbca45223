//! The numeric factorisation `P A Pᵀ = L Lᵀ` on faer's supernodal structure, written for the
//! sizes of a net's Hessian as the solves of `supernodal_solve.rs` are: thousands of
//! supernodes a knot (three columns) wide with about a dozen rows below.
//!
//! faer's own numeric factorisation permutes the matrix at every call and dispatches dense
//! kernels per supernode and per update, whose fixed cost dominates at these sizes. Here the
//! matrix is scattered straight into the factor through a map built once (the permutation
//! folded in), and each supernode is factorised left-looking in plain loops: the updates of
//! the supernodes below it in the elimination tree (CHOLMOD's linked lists of descendants),
//! then the Cholesky factorisation of its column panel.
//!
//! The layout is the one the solves read (see `supernodal_solve.rs`): supernode `s` is a
//! column-major block of `w + m` rows and `w` columns, the diagonal triangle on top and the
//! `m` rows of its pattern below; supernodes are stored in order.

use super::supernodal_solve::{FactorScalar, SolvePlan, Supernode};
use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, MatMut, MatRef, Par};

/// A list end (no supernode).
const NONE: u32 = u32::MAX;

/// Descendants at least this wide update their target by faer's dense matrix product (into
/// the dense buffer, then scattered), narrower ones in plain loops: faer's kernels win on the
/// few wide supernodes at the top of the elimination tree, its dispatch costs more than the
/// work below (`cargo bench --bench cholesky`; 20–32 measured alike, 16 and 48 slower).
const DENSE_UPDATE_WIDTH: usize = 24;

/// Supernodes at least this wide factorise their panel by faer's dense Cholesky and
/// triangular solve, narrower ones in plain loops (measured as `DENSE_UPDATE_WIDTH`).
const DENSE_PANEL_WIDTH: usize = 24;

/// What a numeric factorisation needs beside the solve's plan: where each matrix entry goes
/// and which supernode owns each column. Built once per pattern.
#[derive(Clone, Debug)]
pub struct FactorPlan {
    /// For each stored entry of the matrix (lower triangle, pattern order), its position
    /// among the factor's values.
    pub(super) assembly: Vec<u32>,
    /// The supernode of each column, in the factor's order.
    owner: Vec<u32>,
}

/// The index scratch of a numeric factorisation (allocated with the plan, so a
/// factorisation does not allocate).
#[derive(Clone, Debug)]
pub struct FactorWork {
    /// Local row, in the current supernode's block, of each global row of its structure.
    relative: Vec<u32>,
    /// The descendants waiting to update each supernode: list heads, links, and the first
    /// row of each descendant's pattern not yet applied.
    head: Vec<u32>,
    next: Vec<u32>,
    position: Vec<u32>,
    /// The local rows of the descendant's rows being applied.
    local: Vec<u32>,
}

impl FactorPlan {
    /// The plan for a matrix with the lower-triangle pattern (`col_ptr`, `row_idx`) whose
    /// factor has the structure `solve` and the ordering `inv` (`inv[old] = new`); `None`
    /// where a position does not fit in 32 bits or the structure does not hold an entry
    /// (neither happens for faer's symbolic analysis of that pattern).
    pub fn new(
        solve: &SolvePlan,
        col_ptr: &[usize],
        row_idx: &[usize],
        inv: &[usize],
    ) -> Option<Self> {
        let n = inv.len();
        let mut owner = vec![0u32; n];
        let mut values_end = 0usize;
        for (s, sn) in solve.supernodes.iter().enumerate() {
            let (start, w) = (sn.start as usize, sn.ncols as usize);
            // Supernodes stored in order, each after the one before (what the left-looking
            // loop's split of the values relies on).
            if sn.values < values_end {
                return None;
            }
            values_end = sn.values + (w + sn.rows_len as usize) * w;
            owner[start..start + w].fill(u32::try_from(s).ok()?);
        }
        u32::try_from(values_end).ok()?;
        let mut assembly = Vec::with_capacity(row_idx.len());
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let (a, b) = (inv[i], inv[j]);
                let (r, c) = (a.max(b), a.min(b));
                let sn = &solve.supernodes[owner[c] as usize];
                let (start, w) = (sn.start as usize, sn.ncols as usize);
                let local = if r < start + w {
                    r - start
                } else {
                    w + sn.rows(&solve.rows).binary_search(&(r as u32)).ok()?
                };
                let ld = w + sn.rows_len as usize;
                assembly.push((sn.values + (c - start) * ld + local) as u32);
            }
        }
        let plan = FactorPlan { assembly, owner };
        plan.structure_holds(solve).then_some(plan)
    }

    /// The scratch of a factorisation under this plan.
    pub fn work(&self, solve: &SolvePlan) -> FactorWork {
        let n_supernodes = solve.supernodes.len();
        FactorWork {
            relative: vec![0; self.owner.len()],
            head: vec![NONE; n_supernodes],
            next: vec![NONE; n_supernodes],
            position: vec![0; n_supernodes],
            local: vec![0; solve.widest],
        }
    }

    /// Bytes a plan and its work take for `dim` unknowns, `entries` stored matrix entries and
    /// `n_supernodes` supernodes with at most `widest` rows below a diagonal block (known
    /// before either is allocated).
    pub fn bound_bytes(dim: usize, entries: usize, n_supernodes: usize, widest: usize) -> usize {
        (entries + 2 * dim + 3 * n_supernodes + widest) * std::mem::size_of::<u32>()
    }

    /// Whether every update lands inside its target's structure: the supernodal elimination
    /// property (the rows of a descendant below a supernode's columns are rows of that
    /// supernode), checked once by running the factorisation's lists without arithmetic.
    fn structure_holds(&self, solve: &SolvePlan) -> bool {
        let mut work = self.work(solve);
        let mut stamp = vec![NONE; self.owner.len()];
        for (s, sn) in solve.supernodes.iter().enumerate() {
            let (start, w) = (sn.start as usize, sn.ncols as usize);
            let s32 = s as u32;
            stamp[start..start + w].fill(s32);
            for &i in sn.rows(&solve.rows) {
                stamp[i as usize] = s32;
            }
            let mut d = work.head[s];
            while d != NONE {
                let next = work.next[d as usize];
                let dn = &solve.supernodes[d as usize];
                let rows = &dn.rows(&solve.rows)[work.position[d as usize] as usize..];
                if rows.iter().any(|&i| stamp[i as usize] != s32) {
                    return false;
                }
                let applied = rows
                    .iter()
                    .take_while(|&&i| (i as usize) < start + w)
                    .count();
                self.relink(&mut work, d, dn, solve, applied);
                d = next;
            }
            work.position[s] = 0;
            self.relink(&mut work, s32, sn, solve, 0);
        }
        true
    }

    /// Moves `d` (whose pattern has had `applied` more rows applied) to the list of the
    /// supernode that owns its next row, if any.
    #[inline(always)]
    fn relink(
        &self,
        work: &mut FactorWork,
        d: u32,
        dn: &Supernode,
        solve: &SolvePlan,
        applied: usize,
    ) {
        let position = work.position[d as usize] as usize + applied;
        work.position[d as usize] = position as u32;
        if let Some(&row) = dn.rows(&solve.rows).get(position) {
            let t = self.owner[row as usize] as usize;
            work.next[d as usize] = work.head[t];
            work.head[t] = d;
        }
    }

    /// The dense scratch a factorisation of supernodes at most `widest` columns wide takes
    /// from the stack (faer's dense Cholesky of a panel).
    pub fn stack_req(widest: usize) -> StackReq {
        cholesky_in_place_scratch::<f64>(widest, Par::Seq, Default::default())
    }

    /// Factorises the matrix with these `values` (pattern order) into `factor` (the
    /// supernodal values); of `scratch`, the first has at least `solve.widest` values, the
    /// second [`SolvePlan::dense_len`]; `stack` holds [`FactorPlan::stack_req`] of the widest
    /// supernode. `false` where a pivot is not positive (or not a number): the matrix is not
    /// numerically positive definite and `factor` holds no factorisation.
    pub fn factorise<T: FactorScalar>(
        &self,
        solve: &SolvePlan,
        values: &[f64],
        factor: &mut [T],
        work: &mut FactorWork,
        scratch: (&mut [T], &mut [T]),
        stack: &mut MemStack,
    ) -> bool {
        pulp::Arch::new().dispatch(Factorise {
            plan: self,
            solve,
            values,
            factor,
            work,
            scratch,
            stack,
        })
    }
}

/// The arguments of a factorisation, for pulp's dispatch.
struct Factorise<'a, T> {
    plan: &'a FactorPlan,
    solve: &'a SolvePlan,
    values: &'a [f64],
    factor: &'a mut [T],
    work: &'a mut FactorWork,
    scratch: (&'a mut [T], &'a mut [T]),
    stack: &'a mut MemStack,
}

impl<T: FactorScalar> pulp::WithSimd for Factorise<'_, T> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> bool {
        let Factorise {
            plan,
            solve,
            values,
            factor,
            work,
            scratch: (scratch, dense),
            stack,
        } = self;
        factor.fill(T::default());
        for (&p, &v) in plan.assembly.iter().zip(values) {
            factor[p as usize] = T::from_f64(v);
        }
        plan.left_looking(
            solve,
            work,
            &mut CholeskyKernel {
                factor,
                scratch: (scratch, dense),
                stack,
            },
        )
    }
}

/// What a left-looking factorisation does at each supernode: subtract the update of each
/// descendant, then factorise the panel (a Cholesky factor's, or an LU's two).
pub(super) trait Kernel {
    /// Subtracts the update of descendant `dn`, whose rows from `position` on are applied,
    /// from the supernode whose values start at `values` (columns `start..start + w`, leading
    /// dimension `ld`); returns how many of its rows fell in the columns.
    fn update(
        &mut self,
        solve: &SolvePlan,
        dn: &Supernode,
        position: usize,
        work: &mut FactorWork,
        values: usize,
        shape: (usize, usize, usize),
    ) -> usize;

    /// Factorises the panel of the supernode whose values start at `values` (`w` columns,
    /// leading dimension `ld`); `false` at a pivot it refuses.
    fn panel(&mut self, values: usize, w: usize, ld: usize) -> bool;
}

impl FactorPlan {
    /// The left-looking loop: each supernode in order takes the updates of the descendants on
    /// its list (CHOLMOD's linked lists), then its panel is factorised and it joins the list of
    /// the supernode that owns its next row. `false` where `kernel` refuses a panel.
    #[inline(always)]
    pub(super) fn left_looking(
        &self,
        solve: &SolvePlan,
        work: &mut FactorWork,
        kernel: &mut impl Kernel,
    ) -> bool {
        work.head.fill(NONE);
        for (s, sn) in solve.supernodes.iter().enumerate() {
            let (start, w) = (sn.start as usize, sn.ncols as usize);
            let rows = sn.rows(&solve.rows);
            let ld = w + rows.len();
            for j in 0..w {
                work.relative[start + j] = j as u32;
            }
            for (r, &i) in rows.iter().enumerate() {
                work.relative[i as usize] = (w + r) as u32;
            }
            let mut d = work.head[s];
            while d != NONE {
                let next = work.next[d as usize];
                let dn = &solve.supernodes[d as usize];
                let position = work.position[d as usize] as usize;
                let applied = kernel.update(solve, dn, position, work, sn.values, (start, w, ld));
                self.relink(work, d, dn, solve, applied);
                d = next;
            }
            if !kernel.panel(sn.values, w, ld) {
                return false;
            }
            work.position[s] = 0;
            self.relink(work, s as u32, sn, solve, 0);
        }
        true
    }
}

/// The Cholesky factorisation's kernel: the factor, the update's scratch and the dense
/// panel's stack.
struct CholeskyKernel<'a, T> {
    factor: &'a mut [T],
    scratch: (&'a mut [T], &'a mut [T]),
    stack: &'a mut MemStack,
}

impl<T: FactorScalar> Kernel for CholeskyKernel<'_, T> {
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
        let (before, rest) = self.factor.split_at_mut(values);
        let block = &mut rest[..ld * w];
        let (scratch, dense) = (&mut *self.scratch.0, &mut *self.scratch.1);
        update(
            solve,
            dn,
            position,
            work,
            (before, before),
            (start, w, ld),
            block,
            (scratch, dense),
        )
    }

    #[inline(always)]
    fn panel(&mut self, values: usize, w: usize, ld: usize) -> bool {
        panel(&mut self.factor[values..values + ld * w], w, ld, self.stack)
    }
}

/// Subtracts from the block of the supernode with columns `start..start + w` (leading
/// dimension `ld`) the update of descendant `dn` (values in `before`, and in `multipliers`
/// the factor its update multiplies by: the same values for a Cholesky factor, the other
/// triangle's for an LU), whose rows from `position` on are applied: `A_d[r, :] · B_d[c, :]ᵀ`
/// for its rows `c` in those columns and its rows `r ≥ c` (`A` of `before`, `B` of
/// `multipliers`). Returns how many of its rows fell in the columns.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn update<T: FactorScalar>(
    solve: &SolvePlan,
    dn: &Supernode,
    position: usize,
    work: &mut FactorWork,
    (before, multipliers): (&[T], &[T]),
    (start, w, ld): (usize, usize, usize),
    block: &mut [T],
    (scratch, dense): (&mut [T], &mut [T]),
) -> usize {
    let (wd, md) = (dn.ncols as usize, dn.rows_len as usize);
    let ldd = wd + md;
    let source = &before[dn.values..dn.values + ldd * wd];
    let factors = &multipliers[dn.values..dn.values + ldd * wd];
    let rows = &dn.rows(&solve.rows)[position..];
    let applied = rows
        .iter()
        .take_while(|&&i| (i as usize) < start + w)
        .count();
    let local = &mut work.local[..rows.len()];
    for (l, &i) in local.iter_mut().zip(rows) {
        *l = work.relative[i as usize];
    }
    if wd >= DENSE_UPDATE_WIDTH {
        // C = L_d[rows, :] · L_d[applied rows, :]ᵀ, then column c of C from its row c down.
        let m = rows.len();
        let below =
            MatRef::from_column_major_slice_with_stride(&source[wd + position..], m, wd, ldd);
        let by = MatRef::from_column_major_slice_with_stride(&factors[wd + position..], m, wd, ldd);
        let product = &mut dense[..m * applied];
        matmul(
            MatMut::from_column_major_slice_mut(product, m, applied),
            Accum::Replace,
            below,
            by.subrows(0, applied).transpose(),
            T::from_f64(1.0),
            Par::Seq,
        );
        for c in 0..applied {
            let target = &mut block[(rows[c] as usize - start) * ld..][..ld];
            scatter_subtract(target, &local[c..], &product[c * m + c..(c + 1) * m]);
        }
        return applied;
    }
    // Rows that land on consecutive rows of the target (a descendant's rows are often a run
    // of the target's): subtracted in place, no scatter.
    if local
        .last()
        .is_some_and(|&l| l as usize - local[0] as usize == local.len() - 1)
    {
        for c in 0..applied {
            let len = rows.len() - c;
            let first = wd + position + c;
            let column = |k: usize| &source[k * ldd + first..k * ldd + first + len];
            let factor = |k: usize| factors[k * ldd + first];
            let at = (rows[c] as usize - start) * ld + local[c] as usize;
            multiply_subtract(&mut block[at..at + len], wd, column, factor);
        }
        return applied;
    }
    for c in 0..applied {
        let len = rows.len() - c;
        let sum = &mut scratch[..len];
        sum.fill(T::default());
        let first = wd + position + c;
        let column = |k: usize| &source[k * ldd + first..k * ldd + first + len];
        let factor = |k: usize| factors[k * ldd + first];
        multiply_add(sum, wd, column, factor);
        let target = &mut block[(rows[c] as usize - start) * ld..][..ld];
        scatter_subtract(target, &local[c..], sum);
    }
    applied
}

/// `target[r_i] −= values_i` for the local rows `r_i` of `rows`.
#[inline(always)]
fn scatter_subtract<T: FactorScalar>(target: &mut [T], rows: &[u32], values: &[T]) {
    for (&r, &t) in rows.iter().zip(values) {
        target[r as usize] -= t;
    }
}

/// Factorises a supernode's column panel in place (`ld` rows, `w` columns, column-major):
/// `L_jj = √(a_jj − Σ_k L_jk²)`, the column below divided by it; `false` at a pivot that is
/// not positive.
#[inline(always)]
fn panel<T: FactorScalar>(block: &mut [T], w: usize, ld: usize, stack: &mut MemStack) -> bool {
    if w >= DENSE_PANEL_WIDTH {
        let (mut top, bottom) =
            MatMut::from_column_major_slice_with_stride_mut(block, ld, w, ld).split_at_row_mut(w);
        if cholesky_in_place(
            top.as_mut(),
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .is_err()
        {
            return false;
        }
        // faer refuses a pivot that is not positive; one that is not a number passes its
        // test, so the diagonal is checked here.
        if (0..w).any(|j| {
            let d = top[(j, j)].to_f64();
            !(d > 0.0 && d.is_finite())
        }) {
            return false;
        }
        solve_lower_triangular_in_place(top.as_ref(), bottom.transpose_mut(), Par::Seq);
        return true;
    }
    for j in 0..w {
        let (left, right) = block.split_at_mut(j * ld);
        let column = &mut right[j..ld];
        let done = |k: usize| &left[k * ld + j..k * ld + ld];
        multiply_subtract(column, j, done, |k| left[k * ld + j]);
        let pivot = column[0].to_f64();
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let diagonal = pivot.sqrt();
        column[0] = T::from_f64(diagonal);
        let inverse = T::from_f64(1.0 / diagonal);
        for x in &mut column[1..] {
            *x *= inverse;
        }
    }
    true
}

/// `x ← combine(x, Σ_k c_k a_k)` elementwise over the columns `c_k = column(k)` and their
/// factors `a_k = factor(k)` (a Cholesky update's `c_k[0]`), `k < count` (each column as long
/// as `x`), four at a time and the last one to three together: one pass over `x` for up to
/// four of them (a descendant one knot wide, three columns, is the commonest update and
/// takes one pass). `combine` is an addition or a subtraction.
#[inline(always)]
fn multiply_combine<'a, T: FactorScalar + 'a>(
    x: &mut [T],
    count: usize,
    column: impl Fn(usize) -> &'a [T],
    factor: impl Fn(usize) -> T,
    combine: impl Fn(T, T) -> T,
) {
    let n = x.len();
    let mut k = 0;
    while k + 4 <= count {
        let (c0, c1, c2, c3) = (
            &column(k)[..n],
            &column(k + 1)[..n],
            &column(k + 2)[..n],
            &column(k + 3)[..n],
        );
        let (a0, a1, a2, a3) = (factor(k), factor(k + 1), factor(k + 2), factor(k + 3));
        for i in 0..n {
            x[i] = combine(x[i], (c0[i] * a0 + c1[i] * a1) + (c2[i] * a2 + c3[i] * a3));
        }
        k += 4;
    }
    match count - k {
        3 => {
            let (c0, c1, c2) = (&column(k)[..n], &column(k + 1)[..n], &column(k + 2)[..n]);
            let (a0, a1, a2) = (factor(k), factor(k + 1), factor(k + 2));
            for i in 0..n {
                x[i] = combine(x[i], (c0[i] * a0 + c1[i] * a1) + c2[i] * a2);
            }
        }
        2 => {
            let (c0, c1) = (&column(k)[..n], &column(k + 1)[..n]);
            let (a0, a1) = (factor(k), factor(k + 1));
            for i in 0..n {
                x[i] = combine(x[i], c0[i] * a0 + c1[i] * a1);
            }
        }
        1 => {
            let c0 = &column(k)[..n];
            let a0 = factor(k);
            for i in 0..n {
                x[i] = combine(x[i], c0[i] * a0);
            }
        }
        _ => {}
    }
}

/// `sum += Σ_k c_k a_k` (see [`multiply_combine`]).
#[inline(always)]
fn multiply_add<'a, T: FactorScalar + 'a>(
    sum: &mut [T],
    count: usize,
    column: impl Fn(usize) -> &'a [T],
    factor: impl Fn(usize) -> T,
) {
    multiply_combine(sum, count, column, factor, |t, p| t + p)
}

/// `x −= Σ_k c_k a_k` (see [`multiply_combine`]).
#[inline(always)]
pub(super) fn multiply_subtract<'a, T: FactorScalar + 'a>(
    x: &mut [T],
    count: usize,
    column: impl Fn(usize) -> &'a [T],
    factor: impl Fn(usize) -> T,
) {
    multiply_combine(x, count, column, factor, |t, p| t - p)
}
