//! What a Newton model needs to put a slack twine on the taut side of its kink (its rest
//! length, where the paper's law goes from carrying nothing to `k_1` per unit stretch):
//! `scene/twine_kinks.rs`.

use super::TotalEnergy;

impl TotalEnergy {
    /// Calls `each(k, weight, length)` for every twine an evaluation runs over (see
    /// [`TotalEnergy::evaluated_twines`]) with its length (m) at displacements `z`; folded,
    /// the displacements are expanded once.
    pub fn for_each_twine_length(&self, z: &[f64], mut each: impl FnMut(usize, f64, f64)) {
        let mut run = |full: &[f64]| {
            self.for_each_twine(|k, w| each(k, w, self.twine_vector(full, k).norm()));
        };
        match &self.fold {
            Some(fold) => fold.at(z, run),
            None => run(z),
        }
    }

    /// The vector of twine `k` (m, from its first end to its second) at displacements `z`.
    pub fn twine_vector_at(&self, z: &[f64], k: usize) -> nalgebra::Vector3<f64> {
        match &self.fold {
            Some(fold) => fold.at(z, |full| self.twine_vector(full, k)),
            None => self.twine_vector(z, k),
        }
    }

    /// Rest length of twine `k`, m.
    pub fn rest_length(&self, k: usize) -> f64 {
        self.rest[k]
    }

    /// Axial stiffness of twine `k` just past its rest length, `k_1 / l0` (N/m), times
    /// `weight`: the slope of its tension on the taut side of the kink.
    pub fn taut_axial_stiffness(&self, k: usize, weight: f64) -> f64 {
        self.law.k[0] / self.rest[k] * weight
    }
}
