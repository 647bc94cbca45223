//! The energy's Hessian: its sparsity pattern, the twines' 3×3 stiffness blocks (slack twines
//! regularised, see [`SlackStiffness`]) and their assembly into the full values or — folded —
//! straight into the reduced ones (`fold.rs`).

use super::{SlackStiffness, TotalEnergy, FIXED};
use crate::model::law::TwineLaw;
use nalgebra::{Matrix3, Vector3};

/// Compressed-column lower-triangle sparsity pattern of the Hessian.
#[derive(Clone, Debug, PartialEq)]
pub struct HessianPattern {
    /// Number of unknowns (3 × free nodes).
    pub dim: usize,
    /// Column starts, `dim + 1` entries.
    pub col_ptr: Vec<usize>,
    /// Row of each stored entry, sorted within a column, diagonal first.
    pub row_idx: Vec<usize>,
}

impl HessianPattern {
    /// `out += H v` for the symmetric matrix `H` whose lower triangle has `values` in this
    /// pattern's order (each off-diagonal entry used for both of its places). Each column's
    /// diagonal is its first entry (the pattern's contract), so the loop over the rest needs no
    /// test of the row.
    pub fn add_symmetric_product(&self, values: &[f64], v: &[f64], out: &mut [f64]) {
        assert!(values.len() == self.row_idx.len() && v.len() == self.dim && out.len() == self.dim);
        for (j, bounds) in self.col_ptr.windows(2).enumerate() {
            let (start, end) = (bounds[0], bounds[1]);
            debug_assert_eq!(self.row_idx[start], j, "diagonal first");
            let vj = v[j];
            // The diagonal's term first and the others' sum after it: the old loop's order of
            // additions, kept to the bit (a Morison cold solve at 60° yaw given 5000 iterations
            // converges or not on that rounding: tests/cold_yaw.rs).
            out[j] += values[start] * vj;
            let mut sum = 0.0;
            for (&i, &a) in self.row_idx[start + 1..end]
                .iter()
                .zip(&values[start + 1..end])
            {
                out[i] += a * vj;
                sum += a * v[i];
            }
            out[j] += sum;
        }
    }
}

/// Where a Hessian assembly adds each entry of the full pattern: into the full values, or —
/// folded — into its place in the reduced pattern times the fold's factor (`fold.rs`).
pub(super) trait HessianSink {
    fn add(&mut self, entry: usize, value: f64);
}

/// The full pattern's values.
struct FullValues<'a>(&'a mut [f64]);

impl HessianSink for FullValues<'_> {
    #[inline]
    fn add(&mut self, entry: usize, value: f64) {
        self.0[entry] += value;
    }
}

impl TotalEnergy {
    /// Twine stiffness block `∂²e/∂x_b²` (3×3, N/m), with the slack regularisation.
    #[inline]
    pub(super) fn twine_block(&self, d: &Vector3<f64>, l0: f64) -> Matrix3<f64> {
        twine_stiffness(&self.law, &self.slack, self.slack_scale.get(), d, l0)
    }

    /// Exact Hessian values (slack twines regularised, see [`SlackStiffness`]) in the order of
    /// [`TotalEnergy::pattern`].
    pub fn hessian_values(&self, z: &[f64], values: &mut [f64]) {
        self.hessian_values_recording(z, values, |_, _, _| {});
    }

    /// [`TotalEnergy::hessian_values`], and each twine's axial stiffness in it (N/m, times its
    /// fold weight: the coefficient of its direction's `uuᵀ` in its block) and state (1 taut,
    /// 0 slack) in `axial` and `state`; twines the assembly does not run over (folded: those
    /// that are not representatives) get NaN and 2. The warm steps' correction of their kept
    /// factor for the twines flipped since (`scene/twine_flips.rs`) reads them.
    pub fn hessian_values_and_twine_states(
        &self,
        z: &[f64],
        values: &mut [f64],
        axial: &mut Vec<f64>,
        state: &mut Vec<u8>,
    ) {
        axial.clear();
        axial.resize(self.ends.len(), f64::NAN);
        state.clear();
        state.resize(self.ends.len(), 2);
        self.hessian_values_recording(z, values, |k, a, taut| {
            axial[k] = a;
            state[k] = taut as u8;
        });
    }

    fn hessian_values_recording(
        &self,
        z: &[f64],
        values: &mut [f64],
        record: impl FnMut(usize, f64, bool),
    ) {
        match &self.fold {
            Some(fold) => fold.hessian(z, values, |full, sink| {
                self.assemble_hessian(full, sink, record)
            }),
            None => {
                values.iter_mut().for_each(|v| *v = 0.0);
                self.assemble_hessian(z, &mut FullValues(values), record);
            }
        }
    }

    /// Adds the Hessian blocks at full displacements `z` to `sink`, entry by entry of the full
    /// pattern: the twines' (folded: the representative twines, see
    /// [`TotalEnergy::for_each_twine`]), then the knots' bending, if any (every corner);
    /// `record(k, axial, taut)` told each twine's weighted axial stiffness and state.
    fn assemble_hessian(
        &self,
        z: &[f64],
        sink: &mut impl HessianSink,
        mut record: impl FnMut(usize, f64, bool),
    ) {
        let cp = &self.pattern.col_ptr;
        let scale = self.slack_scale.get();
        self.for_each_twine(|k, weight| {
            let (block, axial, taut) = twine_stiffness_parts(
                &self.law,
                &self.slack,
                scale,
                &self.twine_vector(z, k),
                self.rest[k],
            );
            record(k, axial * weight, taut);
            let block = block * weight;
            let slot = self.slots[k];
            for f in [slot.lo, slot.hi] {
                if f == FIXED {
                    continue;
                }
                for b in 0..3 {
                    let base = cp[3 * f + b];
                    for a in b..3 {
                        sink.add(base + a - b, block[(a, b)]);
                    }
                }
            }
            if slot.lo != FIXED && slot.hi != FIXED {
                let f = slot.lo;
                for b in 0..3 {
                    let base = cp[3 * f + b] + (3 - b) + 3 * slot.neighbour;
                    for a in 0..3 {
                        sink.add(base + a, -block[(a, b)]);
                    }
                }
            }
        });
        if let Some(b) = &self.bending {
            self.add_bending_hessian(b, z, sink);
        }
    }
}

/// Stiffness block `∂²e/∂x_b²` (3×3, N/m) of a twine of rest length `l0` (m) and vector `d`
/// (m) under `law`, slack twines regularised by `slack` scaled by `scale` ∈ [0, 1].
#[inline]
pub(crate) fn twine_stiffness(
    law: &TwineLaw,
    slack: &SlackStiffness,
    scale: f64,
    d: &Vector3<f64>,
    l0: f64,
) -> Matrix3<f64> {
    twine_stiffness_parts(law, slack, scale, d, l0).0
}

/// [`twine_stiffness`], with its axial stiffness (N/m: the coefficient of `uuᵀ`, `u` the
/// twine's direction) and whether the twine is taut.
#[inline]
fn twine_stiffness_parts(
    law: &TwineLaw,
    slack: &SlackStiffness,
    scale: f64,
    d: &Vector3<f64>,
    l0: f64,
) -> (Matrix3<f64>, f64, bool) {
    let length = d.norm();
    let k1 = law.k[0] * scale;
    if length <= 0.0 {
        let axial = slack.axial_fraction * k1 / l0;
        return (Matrix3::identity() * axial, axial, false);
    }
    let u = d / length;
    let uu = u * u.transpose();
    let t = length / l0;
    let (axial, sideways) = if t > 1.0 {
        let (tension, stiffness) = law.tension_stiffness(t);
        (stiffness / l0, tension / length)
    } else {
        (
            slack.axial_fraction * k1 / l0,
            slack.sideways_fraction * k1 / length,
        )
    };
    (
        uu * (axial - sideways) + Matrix3::identity() * sideways,
        axial,
        t > 1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The product equals the dense symmetric matrix's, entry by entry to rounding.
    #[test]
    fn the_symmetric_product_is_the_dense_one() {
        // Lower triangle of a 4×4 symmetric matrix, diagonal first in each column.
        let pattern = HessianPattern {
            dim: 4,
            col_ptr: vec![0, 3, 5, 6, 7],
            row_idx: vec![0, 1, 3, 1, 2, 2, 3],
        };
        let values = [4.0, -1.0, 0.5, 3.0, -2.0, 5.0, 6.0];
        let mut dense = [[0.0; 4]; 4];
        for j in 0..4 {
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                let i = pattern.row_idx[k];
                dense[i][j] = values[k];
                dense[j][i] = values[k];
            }
        }
        let v = [1.0, -2.0, 0.25, 3.0];
        let mut out = [1.0; 4];
        pattern.add_symmetric_product(&values, &v, &mut out);
        for i in 0..4 {
            let want = 1.0 + (0..4).map(|j| dense[i][j] * v[j]).sum::<f64>();
            // Sums of four terms of size ≤ 18: rounding below 1e-14.
            assert!((out[i] - want).abs() < 1e-14, "{i}: {} vs {want}", out[i]);
        }
    }
}
