//! The twine law: energy density `W(t) = Σ_{p=1..n} k_p/(p+1) ((t-1)_+)^(p+1)` of the stretch
//! `t = L/l0` (paper eq. 2.7). Tension `T = W'(t)` in N; a slack twine (t ≤ 1) carries nothing.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Polynomial twine law with coefficients `k_p`, N (k[0] = k_1 multiplies the strain).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwineLaw {
    /// Coefficients k_1 .. k_n, N.
    pub k: Vec<f64>,
}

/// A law that would make the energy non-convex or not coercive, or that has bad numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct LawError(pub String);

impl fmt::Display for LawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "bad twine law: {}", self.0)
    }
}
impl std::error::Error for LawError {}

/// Sample points per grid (uniform and geometric) of the convexity check of a law.
const SAMPLES: usize = 2000;

impl TwineLaw {
    /// The paper's cubic law (4.5): k = 2777, −7884, 86618 N.
    pub fn paper() -> Self {
        TwineLaw {
            k: vec![2777.0, -7884.0, 86618.0],
        }
    }

    /// Linear law `T = k (t − 1)_+`.
    pub fn linear(k: f64) -> Self {
        TwineLaw { k: vec![k] }
    }

    /// Checks: at least one coefficient, all finite, k_1 > 0, the highest nonzero coefficient
    /// > 0, and `W''(t) > 0` for every strain s = t − 1 ≥ 0, so that the energy is convex and
    /// coercive (tension grows without bound). `W''` is a polynomial in s; beyond the Cauchy
    /// bound of its roots it has the sign of its leading term, so sampling [0, bound] finely
    /// (uniformly and geometrically) finds any dip below zero.
    pub fn validate(&self) -> Result<(), LawError> {
        if self.k.is_empty() {
            return Err(LawError("no coefficients".into()));
        }
        if let Some((p, k)) = self.k.iter().enumerate().find(|(_, k)| !k.is_finite()) {
            return Err(LawError(format!("k{} = {k} is not finite", p + 1)));
        }
        if self.k[0] <= 0.0 {
            return Err(LawError(format!(
                "k1 = {} N; the linear stiffness must be > 0",
                self.k[0]
            )));
        }
        let (top, lead) = self
            .k
            .iter()
            .enumerate()
            .rev()
            .find(|(_, k)| **k != 0.0)
            .map(|(p, k)| (p, *k))
            .expect("k1 > 0");
        if lead < 0.0 {
            return Err(LawError(format!(
                "k{} = {lead} N: the highest coefficient must be > 0, or the tension falls \
                 without bound at large stretch",
                top + 1
            )));
        }
        // Cauchy bound of the roots of W''(s) = Σ (p+1) k_{p+1} s^p.
        let lead_w2 = (top as f64 + 1.0) * lead;
        let bound = 1.0
            + self.k[..top]
                .iter()
                .enumerate()
                .map(|(p, k)| ((p as f64 + 1.0) * k / lead_w2).abs())
                .fold(0.0, f64::max);
        let uniform = (0..=SAMPLES).map(|i| bound * i as f64 / SAMPLES as f64);
        let geometric = (0..=SAMPLES).map(|i| bound * (1e-9f64).powf(i as f64 / SAMPLES as f64));
        for s in uniform.chain(geometric) {
            let w2 = self.stiffness(1.0 + s);
            if w2 <= 0.0 {
                return Err(LawError(format!(
                    "W''(t) = {w2} N at strain {s}: the law must stiffen, not soften to zero"
                )));
            }
        }
        Ok(())
    }

    /// Energy density W(t), N (energy of a twine is `l0 W(t)`, J).
    #[inline]
    pub fn energy(&self, t: f64) -> f64 {
        let s = t - 1.0;
        if s <= 0.0 {
            return 0.0;
        }
        // Horner in s: Σ k_p/(p+1) s^(p+1)
        let mut acc = 0.0;
        for (p, k) in self.k.iter().enumerate().rev() {
            acc = acc * s + k / (p as f64 + 2.0);
        }
        acc * s * s
    }

    /// Tension W'(t), N.
    #[inline]
    pub fn tension(&self, t: f64) -> f64 {
        let s = t - 1.0;
        if s <= 0.0 {
            return 0.0;
        }
        let mut acc = 0.0;
        for k in self.k.iter().rev() {
            acc = acc * s + k;
        }
        acc * s
    }

    /// Axial stiffness W''(t), N; for a slack twine the right limit at t = 1 is `k_1` but the
    /// value returned is 0 (no stiffness in compression).
    #[inline]
    pub fn stiffness(&self, t: f64) -> f64 {
        let s = t - 1.0;
        if s < 0.0 {
            return 0.0;
        }
        let mut acc = 0.0;
        for (p, k) in self.k.iter().enumerate().rev() {
            acc = acc * s + (p as f64 + 1.0) * k;
        }
        acc
    }

    /// Tension and stiffness together, `(W'(t), W''(t))`, N.
    #[inline]
    pub fn tension_stiffness(&self, t: f64) -> (f64, f64) {
        let s = t - 1.0;
        if s <= 0.0 {
            return (0.0, 0.0);
        }
        let (mut w1, mut w2) = (0.0, 0.0);
        for (p, k) in self.k.iter().enumerate().rev() {
            w1 = w1 * s + k;
            w2 = w2 * s + (p as f64 + 1.0) * k;
        }
        (w1 * s, w2)
    }

    /// Stretch at which the tension equals `tension` (N ≥ 0), by Newton on the monotone W'.
    pub fn stretch_for_tension(&self, tension: f64) -> f64 {
        if tension <= 0.0 {
            return 1.0;
        }
        let mut t = 1.0 + tension / self.k[0];
        for _ in 0..100 {
            let (w1, w2) = self.tension_stiffness(t);
            let dt = (w1 - tension) / w2;
            t -= dt;
            if dt.abs() <= 4.0 * f64::EPSILON * t {
                break;
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let law = TwineLaw::paper();
        for &t in &[1.0001, 1.001, 1.01, 1.1, 1.3] {
            let h = 1e-7;
            let d1 = (law.energy(t + h) - law.energy(t - h)) / (2.0 * h);
            let d2 = (law.tension(t + h) - law.tension(t - h)) / (2.0 * h);
            // central differences: error O(h²·W''') plus rounding ε·W/h
            assert!(
                (d1 - law.tension(t)).abs() < 1e-6 * law.tension(t).max(1.0),
                "{t}"
            );
            assert!(
                (d2 - law.stiffness(t)).abs() < 1e-5 * law.stiffness(t),
                "{t}"
            );
        }
        assert_eq!(law.energy(0.9), 0.0);
        assert_eq!(law.tension(1.0), 0.0);
    }

    #[test]
    fn paper_law_is_valid_and_softening_law_is_not() {
        assert!(TwineLaw::paper().validate().is_ok());
        assert!(TwineLaw {
            k: vec![100.0, -10_000.0]
        }
        .validate()
        .is_err());
        assert!(TwineLaw { k: vec![f64::NAN] }.validate().is_err());
        // convex near t = 1 but softening at large strain (W'' < 0 for s between ~3.1 and ~74)
        assert!(TwineLaw {
            k: vec![2777.0, 0.0, -100.0, 1.0]
        }
        .validate()
        .is_err());
        assert!(TwineLaw {
            k: vec![2777.0, 5.0]
        }
        .validate()
        .is_ok());
        assert!(TwineLaw { k: vec![] }.validate().is_err());
    }
}
