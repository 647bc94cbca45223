//! Sparse Cholesky `LLᵀ` of a symmetric matrix with a fixed pattern, on faer's supernodal
//! factorisation with an AMD ordering: the symbolic analysis is done once per pattern; each
//! numeric factorisation and solve reuses the preallocated factor storage and workspace, so
//! the Newton loop does not allocate. Runs sequentially: inside an FMU the host owns the threads.
//! A supernodal structure is factorised by codend's own numeric factorisation
//! (`supernodal_factor.rs`: 0.56–0.85× faer's time, no permutation of the matrix per call) and
//! solved by codend's own triangular solves (`supernodal_solve.rs`: ~0.6× faer's on the paper
//! net's half, where faer's per-supernode dispatch dominates); a simplicial one by faer
//! (`cholesky/faer_path.rs`, also the comparison path of the tests and benches). A factor kept
//! in single precision (a preconditioner) can form exact, double-precision factorisations in
//! a storage of its own beside it ([`SparseCholesky::set_exact`]: the tangents at an
//! equilibrium).

use super::supernodal_factor::{FactorPlan, FactorWork};
use super::supernodal_solve::{dense_len, widest_supernode, SolveBuffers, SolvePlan};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::{amd, SupernodalThreshold};
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Par, Side};
use std::fmt;

mod faer_path;
mod lu;

/// A factorisation that failed.
#[derive(Clone, Debug, PartialEq)]
pub enum CholeskyError {
    /// The pattern is not a valid lower-triangle CSC pattern.
    BadPattern(String),
    /// The matrix is not numerically positive definite.
    NotPositiveDefinite,
    /// The factor (with its fill, from the symbolic analysis) and its workspace need more
    /// memory than was allowed; nothing of that size was allocated.
    TooLarge {
        needed_bytes: usize,
        allowed_bytes: usize,
    },
}

impl fmt::Display for CholeskyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CholeskyError::BadPattern(s) => write!(f, "bad sparsity pattern: {s}"),
            CholeskyError::NotPositiveDefinite => f.write_str("matrix not positive definite"),
            CholeskyError::TooLarge {
                needed_bytes,
                allowed_bytes,
            } => write!(
                f,
                "the Cholesky factor needs {} MB (with its fill), more than the {} MB left for it",
                needed_bytes.div_ceil(1 << 20),
                allowed_bytes / (1 << 20)
            ),
        }
    }
}

/// Right-hand sides at most per [`SparseCholesky::solve_columns_in_place`] (its workspace is
/// sized for them): the six inputs of a sensitivity matrix.
pub const MAX_COLUMNS: usize = 6;

/// Which of faer's factorisations to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Faer's own choice, by the ratio of the factorisation's flops to the factor's entries.
    Auto,
    /// Dense blocks of columns with the same pattern, factorised by dense kernels.
    Supernodal,
    /// Column by column.
    Simplicial,
}

/// The variant [`SparseCholesky::with_blocks_within`] uses: supernodal always. Faer's own
/// choice takes the simplicial factorisation for the nets' quarter-folded Hessians, where it is
/// measured slower (`cargo bench --bench cholesky`, README "Why faer").
pub const DEFAULT_VARIANT: Variant = Variant::Supernodal;

/// Factor storage for one sparsity pattern.
pub struct SparseCholesky {
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Position of each diagonal entry in the values array.
    diagonal: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    factor: Factor,
    /// A double-precision factor beside a single-precision `factor`, for solves that must be
    /// exact (the tangents at an equilibrium): allocated at the first factorisation asked in
    /// it ([`SparseCholesky::set_exact`]), then kept.
    exact: Option<Factor>,
    /// Whether the factorisations go to `exact` (on a single-precision `factor`).
    exact_wanted: bool,
    /// Whether the last factorisation is the one in `exact`.
    in_exact: bool,
    workspace: MemBuffer,
    /// Size of `workspace`, bytes.
    workspace_bytes: usize,
    factorised: bool,
    /// The supernodal solve's own plan (`supernodal_solve.rs`), for a supernodal factor; a
    /// simplicial one is solved by faer.
    plan: Option<SolvePlan>,
    /// codend's own numeric factorisation's plan and scratch (`supernodal_factor.rs`), with
    /// the solve's plan; without it faer factorises.
    numeric: Option<(FactorPlan, FactorWork)>,
    /// The upper factor of an LU (`cholesky/lu.rs`), when one has been formed.
    upper: lu::Upper,
}

/// The numeric factor, in double precision, or in single precision with its conversion
/// buffers (a preconditioner: half the memory traffic of a solve, ~1e-4 relative error the
/// Krylov method around it removes).
enum Factor {
    Double(Vec<f64>, SolveBuffers<f64>),
    Single {
        factor: Vec<f32>,
        matrix: Vec<f32>,
        /// faer's solve's single-precision right-hand sides.
        rhs: Vec<f32>,
        buffers: SolveBuffers<f32>,
    },
}

/// Precision of a factor's storage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// f64: a direct solver (Newton).
    Double,
    /// f32 with f64 input and output: a preconditioner (the corrector's kept factorisation).
    Single,
}

impl SparseCholesky {
    /// Symbolic analysis of the lower-triangle pattern (`col_ptr`, `row_idx`); every column must
    /// hold its diagonal entry.
    pub fn new(dim: usize, col_ptr: &[usize], row_idx: &[usize]) -> Result<Self, CholeskyError> {
        Self::with_blocks(dim, col_ptr, row_idx, 1)
    }

    /// As [`SparseCholesky::new`], ordering the unknowns by blocks of `block` consecutive
    /// unknowns (3 for the coordinates of a node): the minimum-degree ordering is computed on
    /// the block graph, `block²` times smaller, and keeps each node's unknowns together.
    pub fn with_blocks(
        dim: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        block: usize,
    ) -> Result<Self, CholeskyError> {
        Self::with_blocks_within(dim, col_ptr, row_idx, block, usize::MAX)
    }

    /// As [`SparseCholesky::with_blocks`], refusing ([`CholeskyError::TooLarge`]) a factor
    /// whose storage, workspace and pattern copy — sized by the symbolic analysis, before any
    /// of them is allocated — would take more than `allowed_bytes`.
    pub fn with_blocks_within(
        dim: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        block: usize,
        allowed_bytes: usize,
    ) -> Result<Self, CholeskyError> {
        Self::with_variant(dim, col_ptr, row_idx, block, allowed_bytes, DEFAULT_VARIANT)
    }

    /// As [`SparseCholesky::with_blocks_within`] with faer's factorisation `variant`.
    pub fn with_variant(
        dim: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        block: usize,
        allowed_bytes: usize,
        variant: Variant,
    ) -> Result<Self, CholeskyError> {
        if col_ptr.len() != dim + 1 || col_ptr[dim] != row_idx.len() {
            return Err(CholeskyError::BadPattern(format!(
                "{} column starts and {} rows for dimension {dim}",
                col_ptr.len(),
                row_idx.len()
            )));
        }
        let mut diagonal = Vec::with_capacity(dim);
        for j in 0..dim {
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            if rows.iter().any(|&i| i < j || i >= dim) || rows.windows(2).any(|w| w[0] >= w[1]) {
                return Err(CholeskyError::BadPattern(format!(
                    "column {j} is not a sorted lower-triangle column"
                )));
            }
            match rows.first() {
                Some(&i) if i == j => diagonal.push(col_ptr[j]),
                _ => {
                    return Err(CholeskyError::BadPattern(format!(
                        "column {j} has no diagonal entry"
                    )))
                }
            }
        }
        let pattern = SymbolicSparseColMatRef::new_checked(dim, dim, col_ptr, None, row_idx);
        let blocked = (block > 1 && dim % block == 0)
            .then(|| block_ordering(dim, col_ptr, row_idx, block))
            .transpose()?;
        let ordering = match &blocked {
            Some((fwd, inv)) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, dim)),
            None => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Lower,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: match variant {
                    Variant::Auto => SupernodalThreshold::AUTO,
                    Variant::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
                    Variant::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                },
                ..Default::default()
            },
        )
        .map_err(|e| CholeskyError::BadPattern(format!("symbolic analysis: {e:?}")))?;
        let widest = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => widest_supernode(s),
            SymbolicCholeskyRaw::Simplicial(_) => 0,
        };
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(MAX_COLUMNS, Par::Seq),
            FactorPlan::stack_req(widest),
        ]);
        let needed_bytes = Self::storage_bytes(&symbolic, req.size_bytes(), dim, row_idx);
        if needed_bytes > allowed_bytes {
            return Err(CholeskyError::TooLarge {
                needed_bytes,
                allowed_bytes,
            });
        }
        let plan = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => SolvePlan::new(s),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        let numeric = match (&plan, symbolic.perm()) {
            (Some(plan), Some(perm)) => FactorPlan::new(plan, col_ptr, row_idx, perm.arrays().1)
                .map(|numeric| {
                    let work = numeric.work(plan);
                    (numeric, work)
                }),
            _ => None,
        };
        let factor = Factor::Double(
            vec![0.0; symbolic.len_val()],
            SolveBuffers::new(plan.as_ref(), dim, MAX_COLUMNS),
        );
        Ok(SparseCholesky {
            dim,
            col_ptr: col_ptr.to_vec(),
            row_idx: row_idx.to_vec(),
            diagonal,
            symbolic,
            factor,
            exact: None,
            exact_wanted: false,
            in_exact: false,
            workspace: MemBuffer::new(req),
            workspace_bytes: req.size_bytes(),
            factorised: false,
            plan,
            numeric,
            upper: lu::Upper::default(),
        })
    }

    /// Bytes a factorisation holds: the symbolic analysis's index arrays (as faer 0.24 lays
    /// them out), and what is allocated after it — factor values, workspace, the copy of the
    /// pattern and the diagonal positions (saturating: a count, not a size).
    fn storage_bytes(
        symbolic: &SymbolicCholesky<usize>,
        workspace: usize,
        dim: usize,
        row_idx: &[usize],
    ) -> usize {
        let indices = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => s.col_ptr().len() + s.row_idx().len() + dim,
            // Supernode bounds and pointers, the row structure and its row-major transpose;
            // then the supernodal solve's plan (half-width rows, four words a supernode), its
            // buffers (with the dense update) and the numeric factorisation's plan and
            // scratch.
            SymbolicCholeskyRaw::Supernodal(s) => {
                4 * (s.n_supernodes() + 1)
                    + 2 * s.row_idx().len()
                    + dim
                    + 1
                    + s.row_idx().len().div_ceil(2)
                    + 4 * s.n_supernodes()
                    + SolveBuffers::<f64>::bound_bytes(dim, MAX_COLUMNS, dense_len(s)) / 8
                    + FactorPlan::bound_bytes(dim, row_idx.len(), s.n_supernodes(), dim).div_ceil(8)
            }
        };
        // Permutation both ways, the pattern copy and the diagonal positions.
        let indices = indices + 2 * dim + (2 * dim + 1 + row_idx.len());
        symbolic
            .len_val()
            .saturating_add(indices)
            .saturating_mul(std::mem::size_of::<f64>())
            .saturating_add(workspace)
    }

    /// Bytes this factorisation holds (see `storage_bytes`; in single precision the values
    /// take half, and the matrix and right-hand side have single-precision copies).
    pub fn bytes(&self) -> usize {
        let double = Self::storage_bytes(
            &self.symbolic,
            self.workspace_bytes,
            self.dim,
            &self.row_idx,
        );
        let exact = if self.exact.is_some() {
            self.exact_storage_bytes()
        } else {
            0
        };
        let double = double.saturating_add(self.lu_bytes());
        match &self.factor {
            Factor::Double(..) => double,
            Factor::Single {
                factor,
                matrix,
                rhs,
                ..
            } => double
                .saturating_sub(factor.len() * std::mem::size_of::<f32>())
                .saturating_add((matrix.len() + rhs.len()) * std::mem::size_of::<f32>())
                .saturating_add(exact),
        }
    }

    /// Bytes the double-precision factor beside a single-precision one takes: its values and
    /// its solve's buffers.
    fn exact_storage_bytes(&self) -> usize {
        let dense = self.plan.as_ref().map_or(0, SolvePlan::dense_len);
        self.symbolic
            .len_val()
            .saturating_mul(std::mem::size_of::<f64>())
            .saturating_add(SolveBuffers::<f64>::bound_bytes(
                self.dim,
                MAX_COLUMNS,
                dense,
            ))
    }

    /// Bytes the next factorisation allocates if it is asked exact ([`SparseCholesky::set_exact`]):
    /// the double-precision factor beside a single-precision one, the first time; else 0.
    pub fn exact_bytes_to_allocate(&self) -> usize {
        match (&self.factor, &self.exact) {
            (Factor::Single { .. }, None) => self.exact_storage_bytes(),
            _ => 0,
        }
    }

    /// Whether the factorisations from now on are exact (double precision, in a storage of
    /// their own beside a single-precision factor, allocated at the first: the caller checks
    /// [`SparseCholesky::exact_bytes_to_allocate`] against its memory limit) or in the
    /// factor's own precision. A solve uses the last factorisation, whichever it is.
    pub fn set_exact(&mut self, exact: bool) {
        self.exact_wanted = exact;
    }

    /// Whether the last factorisation is in double precision.
    pub fn is_exact(&self) -> bool {
        self.factorised && (self.in_exact || matches!(self.factor, Factor::Double(..)))
    }

    /// Chooses the storage of a factorisation about to be formed (allocating the exact one the
    /// first time it is asked).
    fn choose_storage(&mut self) {
        self.in_exact = self.exact_wanted && matches!(self.factor, Factor::Single { .. });
        if self.in_exact && self.exact.is_none() {
            self.exact = Some(Factor::Double(
                vec![0.0; self.symbolic.len_val()],
                SolveBuffers::new(self.plan.as_ref(), self.dim, MAX_COLUMNS),
            ));
        }
    }

    /// Dimension of the matrix.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Switches the factor's storage to `precision` (dropping any factorisation).
    pub fn set_precision(&mut self, precision: Precision) {
        let len = self.symbolic.len_val();
        self.factor = match precision {
            Precision::Double => Factor::Double(
                vec![0.0; len],
                SolveBuffers::new(self.plan.as_ref(), self.dim, MAX_COLUMNS),
            ),
            Precision::Single => Factor::Single {
                factor: vec![0.0; len],
                matrix: vec![0.0; self.row_idx.len()],
                rhs: vec![0.0; self.dim * MAX_COLUMNS],
                buffers: SolveBuffers::new(self.plan.as_ref(), self.dim, MAX_COLUMNS),
            },
        };
        self.exact = None;
        self.in_exact = false;
        self.factorised = false;
        self.upper.active = false;
    }

    /// Positions of the diagonal entries in the values array.
    pub fn diagonal_positions(&self) -> &[usize] {
        &self.diagonal
    }

    /// Marks the factorisation as gone (a solve then panics until the next `factorise`).
    pub fn invalidate(&mut self) {
        self.factorised = false;
    }

    /// Whether the last numeric factorisation succeeded (and a solve is possible).
    pub fn is_factorised(&self) -> bool {
        self.factorised
    }

    /// Whether faer chose its supernodal (dense-block) factorisation.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// Number of stored entries of the factor (a measure of fill-in).
    pub fn factor_entries(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Numeric factorisation of the matrix with these values (pattern order): codend's own
    /// on a supernodal structure (`supernodal_factor.rs`), faer's otherwise.
    pub fn factorise(&mut self, values: &[f64]) -> Result<(), CholeskyError> {
        self.factorised = false;
        self.upper.active = false;
        self.choose_storage();
        let (Some(plan), Some((numeric, work))) = (&self.plan, &mut self.numeric) else {
            return self.factorise_by_faer(values);
        };
        let stack = MemStack::new(&mut self.workspace);
        let ok = match active(&mut self.factor, &mut self.exact, self.in_exact) {
            Factor::Double(factor, buffers) => {
                buffers.factorise(plan, numeric, work, values, factor, stack)
            }
            Factor::Single {
                factor, buffers, ..
            } => buffers.factorise(plan, numeric, work, values, factor, stack),
        };
        if !ok {
            return Err(CholeskyError::NotPositiveDefinite);
        }
        self.factorised = true;
        Ok(())
    }

    /// Solves `A x = rhs` in place with the last factorisation.
    ///
    /// # Panics
    /// If no factorisation succeeded since the last failure (a caller bug).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        self.solve_columns_in_place(rhs, 1);
    }

    /// Solves `A X = B` in place for the `columns` right-hand sides stored one after the other
    /// in `rhs` (column-major, `dim × columns`): one pass over the factor for all of them (the
    /// triangular solves are memory-bound, so a few columns cost little more than one).
    ///
    /// # Panics
    /// If no factorisation succeeded since the last failure, if `columns` is 0 or more than
    /// [`MAX_COLUMNS`], or if `rhs` is not `dim × columns` long (caller bugs).
    pub fn solve_columns_in_place(&mut self, rhs: &mut [f64], columns: usize) {
        self.check_solve(rhs, columns);
        if self.upper.active {
            return self.solve_lu(rhs, columns);
        }
        if let (Some(plan), Some(perm)) = (&self.plan, self.symbolic.perm()) {
            match active(&mut self.factor, &mut self.exact, self.in_exact) {
                Factor::Double(factor, buffers) => {
                    buffers.solve(plan, factor, perm.arrays(), rhs, columns)
                }
                Factor::Single {
                    factor, buffers, ..
                } => buffers.solve(plan, factor, perm.arrays(), rhs, columns),
            }
            return;
        }
        self.faer_solve(rhs, columns);
    }

    /// The contract of a solve (see [`SparseCholesky::solve_columns_in_place`]'s panics).
    fn check_solve(&self, rhs: &[f64], columns: usize) {
        assert!(self.factorised, "solve without a factorisation");
        assert!(
            (1..=MAX_COLUMNS).contains(&columns) && rhs.len() == self.dim * columns,
            "{columns} right-hand sides of {} values for dimension {}",
            rhs.len(),
            self.dim
        );
    }
}

/// The storage of the last factorisation: the exact one beside a single-precision factor when
/// it went there, else the factor's own.
fn active<'a>(
    factor: &'a mut Factor,
    exact: &'a mut Option<Factor>,
    in_exact: bool,
) -> &'a mut Factor {
    match exact {
        Some(e) if in_exact => e,
        _ => factor,
    }
}

/// Minimum-degree ordering of the block graph, expanded to the unknowns (forward, inverse).
fn block_ordering(
    dim: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    block: usize,
) -> Result<(Vec<usize>, Vec<usize>), CholeskyError> {
    let nb = dim / block;
    let mut bcol_ptr = Vec::with_capacity(nb + 1);
    let mut brow_idx = Vec::new();
    bcol_ptr.push(0);
    for bj in 0..nb {
        let start = brow_idx.len();
        for j in bj * block..(bj + 1) * block {
            brow_idx.extend(
                row_idx[col_ptr[j]..col_ptr[j + 1]]
                    .iter()
                    .map(|&i| i / block),
            );
        }
        brow_idx[start..].sort_unstable();
        let mut w = start;
        for r in start..brow_idx.len() {
            if r == start || brow_idx[r] != brow_idx[w - 1] {
                brow_idx[w] = brow_idx[r];
                w += 1;
            }
        }
        brow_idx.truncate(w);
        bcol_ptr.push(brow_idx.len());
    }
    let graph = SymbolicSparseColMatRef::new_checked(nb, nb, &bcol_ptr, None, &brow_idx);
    let (mut bfwd, mut binv) = (vec![0usize; nb], vec![0usize; nb]);
    let mut mem = MemBuffer::new(amd::order_maybe_unsorted_scratch::<usize>(
        nb,
        brow_idx.len(),
    ));
    amd::order_maybe_unsorted(
        &mut bfwd,
        &mut binv,
        graph,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| CholeskyError::BadPattern(format!("block ordering: {e:?}")))?;
    let mut fwd = Vec::with_capacity(dim);
    for &b in &bfwd {
        fwd.extend(b * block..(b + 1) * block);
    }
    let mut inv = vec![0; dim];
    for (new, &old) in fwd.iter().enumerate() {
        inv[old] = new;
    }
    Ok((fwd, inv))
}

#[cfg(test)]
#[path = "cholesky_tests.rs"]
mod tests;
