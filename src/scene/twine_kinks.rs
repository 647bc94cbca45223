//! The corrector's Newton model with the twines that a step stretches past their rest
//! length put on the taut side of their kink.
//!
//! The paper's twines carry nothing slack and `k_1 / l0` (~10⁴–10⁵ N/m) taut: the residual
//! has a kink at every twine's rest length, and the Jacobian at a point sees each twine on the
//! side it is on there. A Newton step that stretches a slack twine past its rest length (its
//! Jacobian says it is soft) lands it taut with a force of its full stiffness times the
//! overshoot: the residual grows 10²–10³-fold and the line search cuts the step to a percent
//! (measured on the paper net's Morison towing, where 50–65 twines of the half net are slack:
//! a third of the steps took 6–22 iterations so). The model here is the piecewise-linear one
//! for each twine the step lands taut: the taut side's axial stiffness (the rank-one
//! `Δk w wᵀ` on its direction, `w` = +u at its second end, −u at its first, folded onto the
//! unknowns) and the taut side's force at the linearisation point, `k_1/l0 · (L − l0) < 0`,
//! on the right-hand side. Twines a step lands slack are left to the line search: losing a
//! tension changes the residual by that tension only (and putting them in too made the
//! model cycle between the sides, measured on the 50×26 net's Morison turn).

use crate::model::TotalEnergy;

/// Most twines the model puts on their taut side; a step that stretches more past their
/// rest length is left to the line search (the iteration is far from its equilibrium).
pub(super) const MAX_KINKS: usize = 24;

/// The twines put on their taut side, with their columns.
pub(crate) struct TwineKinks {
    dim: usize,
    /// Each one: (twine, its weighted axial stiffness on the taut side), in increasing twine
    /// order (`TwineFlips::correct` reads them).
    taut: Vec<(usize, f64)>,
    /// Their directions folded onto the unknowns, `dim` entries each.
    columns: Vec<f64>,
    /// Their stiffness changes `Δk` (N/m, times the fold weight).
    weights: Vec<f64>,
    /// Scratch: the twines the trial point lands taut, with their fold weights.
    landed: Vec<(usize, f64)>,
}

impl TwineKinks {
    /// The model for `dim` unknowns, with no twine on its taut side; its storage
    /// (`MAX_KINKS` vectors of `dim`) is counted in the warm steps' memory estimate
    /// (`budget.rs`).
    pub fn new(dim: usize) -> Self {
        TwineKinks {
            dim,
            taut: Vec::with_capacity(MAX_KINKS),
            columns: Vec::with_capacity(MAX_KINKS * dim),
            weights: Vec::with_capacity(MAX_KINKS),
            landed: Vec::with_capacity(MAX_KINKS + 1),
        }
    }

    /// Forgets the model's twines (at a new linearisation).
    pub fn clear(&mut self) {
        self.taut.clear();
        self.columns.clear();
        self.weights.clear();
    }

    /// The model's twines on their taut side: (twine, weighted axial stiffness there), in
    /// increasing twine order.
    pub fn taut(&self) -> &[(usize, f64)] {
        &self.taut
    }

    /// Puts on their taut side the twines slack at the linearisation `z` (`state` 0 there; 1
    /// taut, 2 not evaluated; `axial` their weighted axial stiffness there) that the trial
    /// point `trial` (`z` plus the step) stretches past their rest length, and adds their taut
    /// force terms to `rhs` (which holds `−R(z)`). False, and nothing changed, when those are the twines it has there
    /// already, when there are none, or when more than [`MAX_KINKS`] are.
    pub fn refine(
        &mut self,
        energy: &TotalEnergy,
        z: &[f64],
        trial: &[f64],
        (state, axial): (&[u8], &[f64]),
        rhs: &mut [f64],
    ) -> bool {
        self.landed.clear();
        let landed = &mut self.landed;
        energy.for_each_twine_length(trial, |k, weight, length| {
            if state[k] == 0 && length > energy.rest_length(k) && landed.len() <= MAX_KINKS {
                landed.push((k, weight));
            }
        });
        self.landed.sort_unstable_by_key(|l| l.0);
        let same = self.landed.len() == self.taut.len()
            && self.landed.iter().zip(&self.taut).all(|(l, t)| l.0 == t.0);
        if same || self.landed.is_empty() || self.landed.len() > MAX_KINKS {
            return false;
        }
        self.clear();
        for &(k, weight) in &self.landed {
            let d = energy.twine_vector_at(z, k);
            let length = d.norm();
            let u = d / length;
            if !u.iter().all(|c| c.is_finite()) {
                continue;
            }
            let taut = energy.taut_axial_stiffness(k, weight);
            let (a, b) = energy.twine_ends(k);
            let start = self.columns.len();
            self.columns.resize(start + self.dim, 0.0);
            let column = &mut self.columns[start..];
            energy.gather_node(a, &(-u), column);
            energy.gather_node(b, &u, column);
            // The taut side's force at z, k_1/l0 (L − l0) < 0, where the present one is 0.
            let force = taut * (length - energy.rest_length(k));
            for (r, w) in rhs.iter_mut().zip(column.iter()) {
                *r -= force * w;
            }
            self.weights.push(taut - axial[k]);
            self.taut.push((k, taut));
        }
        true
    }

    /// `out += Σ Δk w (w·v)` over the model's twines.
    pub fn add_product(&self, v: &[f64], out: &mut [f64]) {
        for (column, c) in self.columns.chunks_exact(self.dim).zip(&self.weights) {
            let dot: f64 = column.iter().zip(v).map(|(w, x)| w * x).sum();
            let s = c * dot;
            for (o, w) in out.iter_mut().zip(column) {
                *o += s * w;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The refined model against the true residual across the kink: a free knot held by three
    //! twines of a linear law, one of them slack, moved so that it lands taut.
    use super::*;
    use crate::model::{SlackStiffness, TwineLaw};
    use crate::net::{Net, Twine};
    use nalgebra::Vector3;

    /// Twine stiffness k (N per unit stretch) of the linear law.
    const K: f64 = 1000.0;

    /// A knot at the origin tied to three fixed nodes at distance 1 m: twine 0 (along x) of
    /// rest length 1.001 m (slack, t = 0.999), twines 1 and 2 of 0.999 m (taut).
    fn knot() -> TotalEnergy {
        let nodes = vec![
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-0.5, 0.8660254037844386, 0.0),
            Vector3::new(-0.5, -0.5, 0.7071067811865476),
        ];
        let twine = |b, rest_length| Twine {
            a: 0,
            b,
            rest_length,
        };
        let twines = vec![twine(1, 1.001), twine(2, 0.999), twine(3, 0.999)];
        let net = Net::new(nodes, twines, vec![false, true, true, true], None).expect("valid");
        TotalEnergy::new(&net, TwineLaw::linear(K), SlackStiffness::default())
    }

    /// `J v` of the exact Hessian at `z` (slack twines regularised as in the corrector at
    /// scale 1) plus the model's terms.
    fn model_product(
        energy: &TotalEnergy,
        hessian: &[f64],
        kinks: &TwineKinks,
        v: &[f64],
    ) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        energy.pattern().add_symmetric_product(hessian, v, &mut out);
        kinks.add_product(v, &mut out);
        out
    }

    /// The Hessian values, the twines' weighted axial stiffnesses and states at `z`.
    fn linearised(energy: &TotalEnergy, z: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<u8>) {
        let (mut hessian, mut axial, mut state) =
            (vec![0.0; energy.pattern().row_idx.len()], vec![], vec![]);
        energy.hessian_values_and_twine_states(z, &mut hessian, &mut axial, &mut state);
        (hessian, axial, state)
    }

    fn largest(v: impl Iterator<Item = f64>) -> f64 {
        v.fold(0.0f64, |m, x| m.max(x.abs()))
    }

    #[test]
    fn a_slack_twine_landed_taut_is_modelled_on_its_taut_side() {
        let energy = knot();
        let z = vec![0.0; 3];
        let (hessian, axial, state) = linearised(&energy, &z);
        assert_eq!(state, vec![0, 1, 1], "twine 0 slack, the others taut");
        let mut r = vec![0.0; 3];
        energy.value_gradient(&z, &mut r);
        // Towards the first fixed node by 2 mm: twine 0 to t ≈ 1.001, 1 mm past its rest length.
        // (z = 0: the step is also the trial point `refine` reads.)
        let step = [-0.002, 0.0, 0.0];
        let mut after = vec![0.0; 3];
        energy.value_gradient(&step, &mut after);

        let plain = model_product(&energy, &hessian, &TwineKinks::new(3), &step);
        let plain_error = largest((0..3).map(|i| r[i] + plain[i] - after[i]));

        let mut kinks = TwineKinks::new(3);
        let mut rhs: Vec<f64> = r.iter().map(|v| -v).collect();
        assert!(kinks.refine(&energy, &z, &step, (&state, &axial), &mut rhs));
        assert_eq!(kinks.taut().len(), 1);
        assert_eq!(kinks.taut()[0].0, 0);
        let refined = model_product(&energy, &hessian, &kinks, &step);
        // The model's residual at z + δ is J'δ − rhs'.
        let model_error = largest((0..3).map(|i| refined[i] - rhs[i] - after[i]));

        // The plain model misses the taut twine's force, K/l0 × 1 mm ≈ 1 N.
        assert!(plain_error > 0.5, "plain model error {plain_error} N");
        // What the refined model leaves is the geometric second-order term, ~ K |δ|²/l0 = 4e-3 N,
        // and the taut twines' sideways terms of the same order (4.5e-3 N here).
        assert!(
            model_error < 1e-2,
            "refined model error {model_error} N (plain {plain_error})"
        );

        // The same step again: the model is on those pieces already, and says so.
        let mut again = r.iter().map(|v| -v).collect::<Vec<_>>();
        assert!(!kinks.refine(&energy, &z, &step, (&state, &axial), &mut again));
        assert_eq!(kinks.taut().len(), 1, "kept");
    }

    #[test]
    fn a_step_that_stretches_no_slack_twine_leaves_the_model_alone() {
        let energy = knot();
        let z = vec![0.0; 3];
        let (_, axial, state) = linearised(&energy, &z);
        let mut kinks = TwineKinks::new(3);
        let mut rhs = vec![0.25, -0.5, 1.0];
        // Away from the first fixed node: twine 0 slacker still.
        assert!(!kinks.refine(&energy, &z, &[0.002, 0.0, 0.0], (&state, &axial), &mut rhs));
        assert!(kinks.taut().is_empty());
        assert_eq!(rhs, vec![0.25, -0.5, 1.0], "right-hand side unchanged");
    }
}
