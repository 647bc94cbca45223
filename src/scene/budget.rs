//! What a scene may spend, known before it is spent: memory sized from the net before anything
//! that grows with the net is allocated, and a wall-clock deadline per solve.
//!
//! A failed allocation aborts the whole process — an FMU's host with every other FMU in it —
//! and no panic boundary catches it. So the memory is checked twice, each time before the
//! allocation, against `SolverSettings::memory_limit_mb`:
//! - before the net is built ([`MemoryEstimate`]): everything linear in the net's counts (the
//!   net, the model and its Hessian pattern, the one-sector guess, the scene's vectors, the
//!   solver's workspace, and each Cholesky factor at its smallest, without fill);
//! - before a Cholesky factor's numeric storage is allocated: its exact size with the fill,
//!   from the symbolic analysis, against what the rest leaves of the limit
//!   ([`MemoryEstimate::newton_allowance`], [`MemoryEstimate::follower_allowance`],
//!   [`MemoryEstimate::warm_allowance`]).
//!
//! Each figure is an upper bound of the heap bytes the structures request (the layout sizes
//! of the vectors; the allocator's own overhead is not counted): `tests/stress.rs` compares
//! the estimate with the peak a counting allocator sees.

use super::config::{Method, NetSource, SceneConfig, SolverSettings};
use super::geometry::NetGeometry;
pub use super::memory_error::MemoryError;
use super::twine_flips::MAX_FLIPS;
use super::twine_kinks::MAX_KINKS;
use super::{Scene, SceneError};
use crate::net::{Codend, CodendSpec, MeshType, Net};
use crate::solver::CholeskyError;
use std::time::{Duration, Instant};

/// Default memory limit, MB: fits a laptop beside its other work.
pub const DEFAULT_MEMORY_LIMIT_MB: usize = 2048;

pub(super) const MB: u64 = 1 << 20;
/// Bytes of a `usize` or an `f64`.
const WORD: u64 = 8;
/// Bytes of a position or force (`Vector3<f64>`).
const VECTOR: u64 = 24;

/// The counts everything that grows with a net is sized from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetSize {
    pub nodes: u64,
    pub twines: u64,
    /// Free (not fixed) nodes: three unknowns each.
    pub free: u64,
    /// Knot rows of a generated cod-end (the one-sector guess has two unknowns per row); 0 for
    /// a net file, which has no guess.
    pub rows: u64,
    /// Knots of one mesh column in a row (T90: the bar's two ends; 1 otherwise, and for a net
    /// file): the cyclic sector guess has three unknowns per such knot and row.
    pub column_knots: u64,
    /// Mesh corners of a generated cod-end (kept by the generator whatever the stiffness), at
    /// most two per twine; 0 for a net file.
    pub corners: u64,
    /// Whether the corners carry a mesh-opening stiffness (k_b > 0): the energy keeps them
    /// resolved, and each couples its two arms' far ends in the Hessian.
    pub bending: bool,
    /// Whether the guess is the cyclic sector (`sector_guess.rs`: T90, square, or any family
    /// with mesh-opening stiffness) rather than the diamond's axisymmetric rows.
    pub cyclic_guess: bool,
}

impl NetSize {
    /// The counts of a generated cod-end of `mesh` netting, with mesh-opening stiffness
    /// when `bending`, without building it (saturating: a count this large is refused anyway;
    /// the corners at their bound of two per twine).
    pub fn of_codend(spec: &CodendSpec, mesh: MeshType, bending: bool) -> Self {
        let around = spec.meshes_around as u64;
        let rows = mesh.rows(spec) as u64;
        let column_knots = mesh.knots_per_column() as u64;
        let per_row = around.saturating_mul(column_knots);
        let knots = rows.saturating_mul(per_row);
        // Twines per mesh column and knot row: diamond and square 2; T90 3 (the bar and its
        // two downstream twines).
        let per_column = match mesh {
            MeshType::T90 { .. } => 3,
            MeshType::Diamond | MeshType::Square => 2,
        };
        let twines = rows.saturating_mul(around).saturating_mul(per_column);
        NetSize {
            nodes: knots.saturating_add(1),
            twines,
            free: knots.saturating_sub(per_row).saturating_add(1),
            rows,
            column_knots,
            corners: twines.saturating_mul(2),
            bending,
            cyclic_guess: mesh != MeshType::Diamond || bending,
        }
    }

    /// The counts of a built net, the generated cod-end it is if any, with mesh-opening
    /// stiffness when `bending`.
    pub fn of_net(net: &Net, codend: Option<&Codend>, bending: bool) -> Self {
        NetSize {
            nodes: net.nodes.len() as u64,
            twines: net.twines.len() as u64,
            free: net.free_count() as u64,
            rows: codend.map_or(0, |c| c.knot_rows() as u64),
            column_knots: codend.map_or(1, |c| c.mesh.knots_per_column() as u64),
            corners: codend.map_or(0, |c| c.corners.len() as u64),
            bending,
            cyclic_guess: codend.is_some_and(|c| c.mesh != MeshType::Diamond || bending),
        }
    }

    /// Stored entries of the lower triangle of the Hessian, at most: a 3×3 block per free
    /// node (6 entries) and one per twine (9); with mesh-opening stiffness one more per corner
    /// (its arms' far ends; the other two pairs are twines).
    fn hessian_entries(&self) -> u64 {
        let corners = if self.bending { self.corners } else { 0 };
        self.free
            .saturating_mul(6)
            .saturating_add(self.twines.saturating_add(corners).saturating_mul(9))
    }

    fn unknowns(&self) -> u64 {
        self.free.saturating_mul(3)
    }
}

/// `Σ count × bytes`, saturating.
fn bytes(items: &[(u64, u64)]) -> u64 {
    items.iter().fold(0u64, |sum, &(count, each)| {
        sum.saturating_add(count.saturating_mul(each))
    })
}

/// The heap a scene of a given size takes, by part, bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub size: NetSize,
    /// The net: positions, twines, fixed flags, per-node directions and angles, and what its
    /// construction holds at the same time.
    pub net: u64,
    /// The one-sector guess (its Newton on about `2 rows` unknowns, banded) and the mapping of
    /// its solution onto the net.
    pub guess: u64,
    /// The model: twine ends, rest and reference vectors, loads, the Hessian pattern.
    pub model: u64,
    /// The scene's vectors: the equilibrium, its saved copy, candidate, loads, unknowns, and
    /// the output summary's temporaries.
    pub scene: u64,
    /// The minimiser's workspace: Newton's vectors, Hessian values, pattern copy, symbolic
    /// analysis scratch and its factor at the smallest (no fill); or CG's vectors.
    pub solver: u64,
    /// The Newton–Krylov workspace when the loads follow the net (0 otherwise): two Hessians,
    /// GMRES's basis, the factor at the smallest, the residual's vectors.
    pub follower: u64,
    /// The Newton–Krylov workspace without its Cholesky factor (also when `follower` is 0: a
    /// catch that comes later builds it).
    follower_rest: u64,
    /// The warm steps' workspace (`scene/corrector.rs`): the corrector's Krylov vectors, the
    /// Jacobian's Hessian and its factorised copy, the predictor's four past equilibria, the
    /// kept factor at its smallest (single precision).
    pub warm: u64,
    /// The same without its Cholesky factor.
    warm_rest: u64,
    /// A Cholesky factor at its smallest with the scratch of its analysis: what must be left
    /// before an analysis starts (it allocates before it knows the fill).
    factor_floor: u64,
}

impl MemoryEstimate {
    /// The estimate for a net of `size` solved by `method`, with the loads that follow the net
    /// when `follows`.
    pub fn new(size: NetSize, method: Method, follows: bool) -> Self {
        let (n, t, f) = (size.nodes, size.twines, size.free);
        let unknowns = size.unknowns();
        let entries = size.hessian_entries();
        // Per node: position, lift direction, angle, fixed flag, and the generator's cone or
        // a net file's initial positions; per twine: two ends and a rest length, and as much
        // again while the generator or the file reader builds them.
        // A generated net's mesh corners: knot, two twines, rest angle, opening measure.
        let net = bytes(&[
            (n, 3 * VECTOR + 2 * WORD),
            (t, 6 * WORD),
            (size.corners, 5 * WORD),
        ]);
        // The sector: about 2 unknowns per row, each with 7 Newton vectors, 4 Hessian entries
        // (values, rows), a factor of at most the band's 4 entries per column (values, rows in
        // the symbolic analysis) and its ordering's scratch: well under 40 words an unknown.
        // The mapping: the positions, an incoming-twine list per node (a Vec header and its
        // entries), per-node loads and radial directions.
        let axisymmetric = bytes(&[
            (size.rows, 2 * 40 * WORD),
            (n, 3 * VECTOR + 3 * WORD),
            (t, WORD),
        ]);
        // The cyclic sector: three unknowns per knot of a mesh column and row, the band wider
        // (a knot coupled to its column's and the next columns' knots in three rows, and the
        // corners' arm ends): under 80 words an unknown. Its twines and corners (8 words
        // each), a rotation per mesh column (at most one per node); the diamond net's
        // axisymmetric start beside it (at most as large as the above), and per node the start,
        // the shape, loads, directions, the expanded sector and the diamond's positions.
        let cyclic = if size.cyclic_guess {
            let unknowns = size
                .rows
                .saturating_mul(size.column_knots)
                .saturating_mul(3)
                .saturating_add(1);
            bytes(&[
                (unknowns, 80 * WORD),
                (t, 8 * WORD),
                (size.corners, 8 * WORD),
                (n, 9 * WORD + 8 * VECTOR),
            ])
            .saturating_add(axisymmetric)
        } else {
            0
        };
        let guess = axisymmetric.max(cyclic);
        // Node → unknown map, reference positions; per free node its id, load and the pattern's
        // column starts (3) and its list of higher neighbours while the pattern is built; per
        // twine its ends, rest length, reference vector, Hessian slot (3 words) and a
        // neighbour entry; the pattern's row indices. With mesh-opening stiffness per corner
        // its resolved form (8 words), its Hessian slots (12) and a neighbour entry while the
        // pattern is built (3).
        let bent_corners = if size.bending { size.corners } else { 0 };
        let model = bytes(&[
            (n, WORD + VECTOR),
            (f, WORD + VECTOR + 3 * WORD + 3 * WORD),
            (t, 2 * WORD + WORD + VECTOR + 3 * WORD + WORD),
            (bent_corners, 23 * WORD),
            (entries, WORD),
        ]);
        // The equilibrium, its copy saved by a solve, the candidate, the loads, the outputs'
        // force and tension temporaries and their kept nodal forces (with stiffness, the
        // corners' forces); the unknowns; a
        // tension per twine in the summary; the profile (three numbers per knot row).
        let bending_forces = if size.bending { n } else { 0 };
        let scene = bytes(&[
            (n, 7 * VECTOR),
            (bending_forces, VECTOR),
            (unknowns, WORD),
            (t, WORD),
            (size.rows, 3 * WORD),
        ]);
        // A factor holds at least the matrix's entries (values); its analysis copies the
        // pattern (permuted) and orders it (AMD: a few words per entry and per unknown).
        let factor_minimum = bytes(&[(entries, WORD)]);
        let factor_analysis = bytes(&[(entries, 3 * WORD), (unknowns, 12 * WORD)]);
        let newton = bytes(&[
            // Hessian values and the factor's copy of the pattern (rows, column starts,
            // diagonal positions); six vectors.
            (entries, 2 * WORD),
            (unknowns, 3 * WORD + 6 * WORD),
        ])
        .saturating_add(factor_minimum)
        .saturating_add(factor_analysis);
        let solver = match method {
            Method::Newton => newton,
            Method::Cg => bytes(&[(unknowns, 6 * WORD)]),
        };
        // Two Hessians and the factor's pattern copy; the pseudo-time scaling, GMRES's 31 basis
        // vectors and 2 more, Newton–Krylov's 5; per node the residual's positions, loads,
        // linearisation point, direction and load change; per twine the load Jacobian's 3×3
        // block at the linearisation point; the factor's analysis.
        let follower_rest = bytes(&[
            (entries, 3 * WORD),
            (unknowns, (1 + 33 + 5 + 3) * WORD),
            (n, 5 * VECTOR),
            (t, 9 * WORD),
        ])
        .saturating_add(factor_analysis);
        let follower = if follows {
            follower_rest.saturating_add(factor_minimum)
        } else {
            0
        };
        // Hessian and factorised copy and the factor's pattern copy; CG's 6 vectors, flexible
        // GMRES(20)'s 21 + 20 and its 2 more, the corrector's 7, the flipped twines'
        // correction's two per flip, the kink model's one per twine; per node
        // the residual's positions, loads, linearisation point, direction and load change,
        // and the predictor's four equilibria and extrapolation; per twine the load
        // Jacobian's 3×3 block and the correction's two axial stiffnesses and states (3
        // words); the factor's analysis. (The sensitivities' block workspace is checked when
        // it is built, `Scene::tangents_of_half`.)
        let per_unknown = 6 + 43 + 7 + 2 * MAX_FLIPS as u64 + MAX_KINKS as u64;
        let warm_rest = bytes(&[
            (entries, 3 * WORD),
            (unknowns, per_unknown * WORD),
            (n, 10 * VECTOR),
            (t, (9 + 3) * WORD),
        ])
        .saturating_add(factor_analysis);
        let warm = warm_rest.saturating_add(factor_minimum / 2);
        MemoryEstimate {
            size,
            net,
            guess,
            model,
            scene,
            solver,
            follower,
            follower_rest,
            warm,
            warm_rest,
            factor_floor: factor_minimum.saturating_add(factor_analysis),
        }
    }

    /// All parts, bytes.
    pub fn total(&self) -> u64 {
        self.without_warm().saturating_add(self.warm)
    }

    /// All parts but the warm steps' workspace, bytes.
    fn without_warm(&self) -> u64 {
        bytes(&[
            (1, self.net),
            (1, self.guess),
            (1, self.model),
            (1, self.scene),
            (1, self.solver),
            (1, self.follower),
        ])
    }

    /// The scene's bytes with the solver workspaces that exist at their real size (`built`,
    /// as their symbolic analyses sized them; `None` in it: not built, at the estimate).
    pub fn in_use(&self, built: Workspaces) -> u64 {
        let solver = built.newton.map_or(self.solver, |b| b as u64);
        let follower = built.follower_factor.map_or(self.follower, |b| {
            self.follower_rest.saturating_add(b as u64)
        });
        // The warm workspace is optional (a step without room for it takes the minimisation
        // path): it counts once built.
        let warm = built
            .warm_factor
            .map_or(0, |b| self.warm_rest.saturating_add(b as u64));
        bytes(&[
            (1, self.net),
            (1, self.guess),
            (1, self.model),
            (1, self.scene),
            (1, solver),
            (1, follower),
            (1, warm),
            (1, built.mirror_fold.unwrap_or(0) as u64),
            (1, built.derivative_blocks),
        ])
    }

    /// Refuses `what`, a workspace of `needed` bytes built on demand, when the scene as it is
    /// (`built`) leaves less than that of `limit` bytes.
    pub(crate) fn room_for(
        &self,
        what: &str,
        needed: u64,
        limit: u64,
        built: Workspaces,
    ) -> Result<(), SceneError> {
        let left = limit.saturating_sub(self.in_use(built));
        if needed <= left {
            return Ok(());
        }
        Err(SceneError::Memory(MemoryError {
            what: what.to_string(),
            needed_bytes: needed,
            limit_bytes: limit,
            at_least: false,
            left_bytes: Some(left),
            detail: "the rest of the scene and its solver workspaces leave less than that".into(),
        }))
    }

    /// Bytes left of `limit` for Newton's workspace (its own part of the estimate included),
    /// beside the rest of the scene (see [`MemoryEstimate::in_use`]).
    pub fn newton_allowance(&self, limit: u64, built: Workspaces) -> usize {
        let others = self
            .in_use(Workspaces {
                newton: None,
                ..built
            })
            .saturating_sub(self.solver);
        to_usize(limit.saturating_sub(others))
    }

    /// Bytes left of `limit` for the Newton–Krylov workspace's Cholesky factor, beside the
    /// rest of the scene and of that workspace (see [`MemoryEstimate::in_use`]).
    pub fn follower_allowance(&self, limit: u64, built: Workspaces) -> usize {
        let others = self
            .in_use(Workspaces {
                follower_factor: None,
                ..built
            })
            .saturating_sub(self.follower)
            .saturating_add(self.follower_rest);
        to_usize(limit.saturating_sub(others))
    }

    /// Bytes left of `limit` for the warm steps' Cholesky factor, beside the rest of the scene
    /// and of that workspace (see [`MemoryEstimate::in_use`]).
    pub fn warm_allowance(&self, limit: u64, built: Workspaces) -> usize {
        let others = self
            .in_use(Workspaces {
                warm_factor: None,
                ..built
            })
            .saturating_add(self.warm_rest);
        to_usize(limit.saturating_sub(others))
    }

    /// Refuses to start the symbolic analysis of `what`'s factor when `allowed` bytes cannot
    /// hold even the factor without fill and the analysis's scratch (the analysis allocates
    /// before it knows the fill). `limit`: the memory limit, bytes.
    pub(crate) fn room_for_factor(
        &self,
        what: &str,
        allowed: usize,
        limit: u64,
    ) -> Result<(), SceneError> {
        if (allowed as u64) >= self.factor_floor {
            return Ok(());
        }
        Err(SceneError::Memory(MemoryError {
            what: what.to_string(),
            needed_bytes: self.factor_floor,
            limit_bytes: limit,
            at_least: true,
            left_bytes: Some(allowed as u64),
            detail: "its Cholesky factor without fill and the scratch of its analysis, before \
                     the analysis started"
                .into(),
        }))
    }

    /// Checks the estimate against `limit_mb`.
    pub fn check(&self, limit_mb: usize) -> Result<(), MemoryError> {
        let limit = limit_bytes(limit_mb);
        // The warm steps' workspace is not needed to exist: a step that finds no room for it
        // takes the minimisation path. Summed without it (not total − warm: both saturate for
        // a huge net, and their difference would be 0).
        let needed = self.without_warm();
        if needed <= limit {
            return Ok(());
        }
        let per_knot = (needed / self.size.nodes.max(1)).max(1);
        Err(MemoryError {
            what: format!(
                "a net of {} knots and {} twines",
                self.size.nodes, self.size.twines
            ),
            needed_bytes: needed,
            limit_bytes: limit,
            at_least: true,
            left_bytes: None,
            detail: format!(
                "about {} bytes a knot: at this limit a net of this kind can have about {} knots",
                per_knot,
                limit / per_knot
            ),
        })
    }
}

/// Bytes of the solver workspaces a scene has built (`None`: not built).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Workspaces {
    /// Newton's whole workspace.
    pub newton: Option<usize>,
    /// The Newton–Krylov workspace's Cholesky factor.
    pub follower_factor: Option<usize>,
    /// The warm steps' Cholesky factor.
    pub warm_factor: Option<usize>,
    /// The energy's reduction to its mirror-symmetric unknowns (`scene/symmetry.rs`).
    pub mirror_fold: Option<usize>,
    /// The sensitivities' lockstep Krylov workspaces (`scene/tangent.rs`) and the tangents
    /// kept with their columns (`scene/sensitivity.rs`), bytes (0: none).
    pub derivative_blocks: u64,
}

fn to_usize(bytes: u64) -> usize {
    usize::try_from(bytes).unwrap_or(usize::MAX)
}

/// `limit_mb` in bytes.
pub fn limit_bytes(limit_mb: usize) -> u64 {
    (limit_mb as u64).saturating_mul(MB)
}

/// Whether the loads of `config` follow the net from the start (the Newton–Krylov workspace
/// counts then; a catch that comes later is checked when its workspace is built).
fn follows(config: &SceneConfig) -> bool {
    config.loads.follows_the_net() || config.catch.blocked_meshes > 0.0
}

/// Checks the budgets of `config` and, for a generated cod-end, its memory from the mesh
/// counts, before anything of the net is built.
pub(crate) fn check_before_the_net(config: &SceneConfig) -> Result<(), SceneError> {
    let s = &config.solver;
    validate(s).map_err(SceneError::Config)?;
    if let NetSource::Codend(spec) = &config.net {
        let bending = config.opening_stiffness > 0.0;
        MemoryEstimate::new(
            NetSize::of_codend(spec, config.mesh, bending),
            s.method,
            follows(config),
        )
        .check(s.memory_limit_mb)?;
    }
    Ok(())
}

/// The memory estimate of the built net of `config`, checked (a net file's first check).
pub(crate) fn check_the_net(
    config: &SceneConfig,
    geometry: &NetGeometry,
) -> Result<MemoryEstimate, SceneError> {
    let size = NetSize::of_net(
        geometry.net(),
        geometry.codend(),
        config.opening_stiffness > 0.0,
    );
    let estimate = MemoryEstimate::new(size, config.solver.method, follows(config));
    estimate.check(config.solver.memory_limit_mb)?;
    Ok(estimate)
}

/// The error of a failed symbolic analysis for `what` (a solver workspace) under a memory
/// limit of `limit` bytes: the memory message when its factor was too large.
pub(crate) fn analysis_error(what: &str, e: CholeskyError, limit: u64) -> SceneError {
    match e {
        CholeskyError::TooLarge {
            needed_bytes,
            allowed_bytes,
        } => SceneError::Memory(MemoryError {
            what: what.to_string(),
            needed_bytes: needed_bytes as u64,
            limit_bytes: limit,
            at_least: false,
            left_bytes: Some(allowed_bytes as u64),
            detail: "sized with its Cholesky factor's fill by the symbolic analysis, before the \
                     factor was allocated"
                .into(),
        }),
        e => SceneError::Config(format!("Hessian analysis failed: {e}")),
    }
}

impl Scene {
    /// Bytes the scene takes, estimated from the net's size, with its solver workspaces at
    /// their real size once built (their factors' fill included).
    pub fn memory_in_use(&self) -> u64 {
        self.memory.in_use(self.workspaces())
    }

    /// The solver workspaces built so far, at their real size.
    pub(super) fn workspaces(&self) -> Workspaces {
        Workspaces {
            newton: self.newton_bytes(),
            follower_factor: self.follower_factor_bytes(),
            warm_factor: [&self.warm, &self.warm_odd, &self.warm_odd_y]
                .iter()
                .filter_map(|w| w.as_ref().map(|w| w.factor_bytes()))
                .reduce(usize::saturating_add),
            mirror_fold: self.energy.is_folded().then(|| self.energy.fold_bytes()),
            derivative_blocks: [&self.warm, &self.warm_odd, &self.warm_odd_y]
                .iter()
                .filter_map(|w| w.as_ref()?.block.as_ref().map(|b| b.bytes()))
                .fold(0, u64::saturating_add)
                .saturating_add(self.sensitivities.as_ref().map_or(0, |k| k.tangent_bytes())),
        }
    }

    pub(super) fn newton_bytes(&self) -> Option<usize> {
        self.newton.as_ref().map(|n| n.bytes())
    }

    pub(super) fn follower_factor_bytes(&self) -> Option<usize> {
        self.follower.as_ref().map(|f| f.factor_bytes())
    }
}

/// The wall-clock deadline of a solve that started at `start` (`None`: no time budget, or one
/// too long to represent).
pub fn deadline(settings: &SolverSettings, start: Instant) -> Option<Instant> {
    let budget = Duration::try_from_secs_f64(settings.max_seconds).ok();
    budget
        .filter(|_| settings.max_seconds > 0.0)
        .and_then(|d| start.checked_add(d))
}

/// Checks the budgets themselves: a memory limit of at least 1 MB, a time budget finite and
/// >= 0.
pub fn validate(settings: &SolverSettings) -> Result<(), String> {
    if settings.memory_limit_mb == 0 {
        return Err("solver memory_limit_mb = 0; it must be >= 1".into());
    }
    if !(settings.max_seconds.is_finite() && settings.max_seconds >= 0.0) {
        return Err(format!(
            "solver max_seconds = {} s; it must be finite and >= 0 (0: no time budget)",
            settings.max_seconds
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
