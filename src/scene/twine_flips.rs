//! The kept factorisation corrected for the twines that went taut or slack since it was
//! formed.
//!
//! A twine that crosses its rest length changes the Jacobian by far more than anything else
//! a warm step does to it: taut, its axial stiffness is `W''(t)/l0` (the paper's law: k1/l0,
//! ~10⁴–10⁵ N/m); slack, the regularisation's small fraction of it. A kept factor that has
//! the twine on the other side preconditions that direction wrongly by that ratio, and each
//! such twine costs Krylov products (measured on the 50×26 net's Morison towing: 3–5 products
//! at the second Newton iteration of a step, with a factor one iteration old and 3–5 twines
//! flipped since). Each flipped twine's change is, to the sideways terms of the order of its
//! tension, the rank-one `Δk w wᵀ` on its direction (`w` = +u at its second end, −u at its
//! first, folded onto the unknowns): the preconditioner becomes `M + W C Wᵀ`, solved by
//! Woodbury's identity (`solver::LowRankCorrection`).

use crate::model::TotalEnergy;
use crate::solver::{LowRankCorrection, SparseCholesky, MAX_COLUMNS};

/// Most flipped twines corrected; with more, none is (a factorisation that far behind is
/// renewed by the corrector's own rule soon). On the 50×26 net's Morison towing 85 % of the
/// linearisations had at most 4 flipped twines since the kept factor, 95 % at most 12.
/// Counted in the warm steps' memory estimate (`budget.rs`): two vectors of the unknowns per
/// flip, two stiffnesses and states per twine.
pub(super) const MAX_FLIPS: usize = 12;

/// What the correction keeps: the twines' states at the factorisation and at the last
/// linearisation, and the correction itself.
pub(crate) struct TwineFlips {
    /// Axial stiffness (N/m, times the fold weight) and state (1 taut, 0 slack, 2 not an
    /// evaluated twine) of each twine at the kept factorisation; empty without one.
    factor_axial: Vec<f64>,
    factor_state: Vec<u8>,
    /// The same at the last linearisation.
    axial: Vec<f64>,
    state: Vec<u8>,
    correction: LowRankCorrection,
    /// Scratch: the twines flipped at the last linearisation (at most `MAX_FLIPS`) with their
    /// stiffness changes.
    flipped: Vec<(usize, f64)>,
}

impl TwineFlips {
    pub fn new(dim: usize) -> Self {
        TwineFlips {
            factor_axial: Vec::new(),
            factor_state: Vec::new(),
            axial: Vec::new(),
            state: Vec::new(),
            correction: LowRankCorrection::new(dim, MAX_FLIPS),
            flipped: Vec::with_capacity(MAX_FLIPS + 1),
        }
    }

    /// The Hessian values at `z` into `values`, the twines' states there kept
    /// ([`TotalEnergy::hessian_values_and_twine_states`]), and a column for each twine whose
    /// state differs from the kept factorisation's (none if more than [`MAX_FLIPS`] do). A
    /// twine already corrected at an earlier linearisation on the same factorisation keeps its
    /// column (its direction there) and its solve with the factor, with its stiffness change
    /// updated: only the newly flipped twines cost a solve. Measured in instructions
    /// (callgrind, BENCHMARKS.md, *The flipped twines' columns kept*): the paper net's towing
    /// at 10 Hz under the paper loads −6.5 %, the 50×26 net's under Morison drag −2.3 %.
    pub fn linearise(&mut self, energy: &TotalEnergy, z: &[f64], values: &mut [f64]) {
        energy.hessian_values_and_twine_states(z, values, &mut self.axial, &mut self.state);
        self.correct(energy, z, &[]);
    }

    /// The correction of the kept factor for the twines whose state at the last
    /// linearisation differs from the factor's, the twines in `taut` (twine, weighted axial
    /// stiffness; in increasing twine order) taken as taut with that stiffness.
    pub fn correct(&mut self, energy: &TotalEnergy, z: &[f64], taut: &[(usize, f64)]) {
        self.flipped.clear();
        if self.factor_state.len() != self.state.len() {
            self.correction.clear();
            return;
        }
        let mut o = 0;
        for k in 0..self.state.len() {
            let (mut now, mut axial) = (self.state[k], self.axial[k]);
            while o < taut.len() && taut[o].0 < k {
                o += 1;
            }
            if o < taut.len() && taut[o].0 == k {
                (now, axial) = (1, taut[o].1);
            }
            let then = self.factor_state[k];
            if now != 2 && then != 2 && now != then {
                self.flipped.push((k, axial - self.factor_axial[k]));
                if self.flipped.len() > MAX_FLIPS {
                    break;
                }
            }
        }
        if self.flipped.len() > MAX_FLIPS {
            self.flipped.clear();
        }
        let flipped = &self.flipped;
        self.correction
            .retain_keys(|key| flipped.iter().any(|f| f.0 == key));
        for &(k, c) in &self.flipped {
            if self.correction.set_weight(k, c) {
                continue;
            }
            let u = energy.twine_direction(z, k);
            if !u.iter().all(|c| c.is_finite()) {
                continue;
            }
            let (a, b) = energy.twine_ends(k);
            if let Some(column) = self.correction.push_keyed(k, c) {
                energy.gather_node(a, &(-u), column);
                energy.gather_node(b, &u, column);
            }
        }
    }

    /// Each twine's state (1 taut, 0 slack, 2 not evaluated) and weighted axial stiffness at
    /// the last linearisation.
    pub fn linearised_states(&self) -> (&[u8], &[f64]) {
        (&self.state, &self.axial)
    }

    /// At a new factorisation at the point of the last linearisation: its twines' states
    /// are the present ones, and nothing needs correcting.
    pub fn at_refactorise(&mut self) {
        self.factor_axial.clone_from(&self.axial);
        self.factor_state.clone_from(&self.state);
        self.correction.clear();
    }

    /// Forgets the kept factorisation's states (with the factorisation itself).
    pub fn forget(&mut self) {
        self.factor_axial.clear();
        self.factor_state.clear();
        self.correction.clear();
    }

    /// `v ← (M + W C Wᵀ)⁻¹ r` for `v = M⁻¹ r` solved with `factor`.
    pub fn apply(&mut self, factor: &mut SparseCholesky, v: &mut [f64]) {
        self.correction.apply(v, MAX_COLUMNS, |columns, count| {
            factor.solve_columns_in_place(columns, count)
        });
    }
}
