//! The opening curve Γ in the plane x = 0 and which row-0 knots are fixed on it.

use super::NetError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Shape of the opening. Sizes in metres; y is the first transverse axis, z the second.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum Opening {
    /// Ellipse with semi-axes `a` (along y) and `b` (along z); knot at `(0, a cos 2πu, b sin 2πu)`.
    Ellipse { a: f64, b: f64 },
    /// Rectangle with half-sides `a` (along y) and `b` (along z); knots equally spaced along the
    /// perimeter by arc length, u = 0 at (0, a, 0), turning towards +z.
    Rectangle { a: f64, b: f64 },
    /// Only the row-0 knots at u = 0, 1/4, 1/2, 3/4 are fixed, at their ellipse positions; the
    /// other row-0 knots are free.
    FourKnots { a: f64, b: f64 },
}

impl Opening {
    /// The paper's circle of radius 0.8 m.
    pub fn paper_circle() -> Self {
        Opening::Ellipse { a: 0.8, b: 0.8 }
    }

    /// Semi-axes or half-sides (a, b), m.
    pub fn size(&self) -> (f64, f64) {
        match *self {
            Opening::Ellipse { a, b }
            | Opening::Rectangle { a, b }
            | Opening::FourKnots { a, b } => (a, b),
        }
    }

    /// The same shape with other sizes.
    pub fn with_size(&self, a: f64, b: f64) -> Self {
        match self {
            Opening::Ellipse { .. } => Opening::Ellipse { a, b },
            Opening::Rectangle { .. } => Opening::Rectangle { a, b },
            Opening::FourKnots { .. } => Opening::FourKnots { a, b },
        }
    }

    /// Checks that both sizes are finite and strictly positive.
    pub fn validate(&self) -> Result<(), NetError> {
        let (a, b) = self.size();
        for (name, v) in [("a", a), ("b", b)] {
            if !v.is_finite() {
                return Err(NetError::BadOpening(format!("{name} = {v} is not finite")));
            }
            if v <= 0.0 {
                return Err(NetError::BadOpening(format!(
                    "{name} = {v} m; opening sizes must be > 0"
                )));
            }
        }
        Ok(())
    }

    /// Point Γ(u) of the opening curve for the angular coordinate `u` (fraction of a turn), m.
    pub fn point(&self, u: f64) -> Vector3<f64> {
        self.point_on(u, unit_circle(u))
    }

    /// [`Opening::point`] with `circle = unit_circle(u)` computed beforehand (a net's knots
    /// keep theirs: no trigonometry per call).
    pub fn point_on(&self, u: f64, circle: (f64, f64)) -> Vector3<f64> {
        match *self {
            Opening::Ellipse { a, b } | Opening::FourKnots { a, b } => {
                Vector3::new(0.0, a * circle.0, b * circle.1)
            }
            Opening::Rectangle { a, b } => rectangle_point(a, b, u),
        }
    }

    /// Derivatives `(∂Γ/∂a, ∂Γ/∂b)` of the point [`Opening::point`] with respect to the sizes,
    /// m/m. Exact: the ellipse is linear in (a, b), the rectangle's arc-length walk linear on
    /// each side (at a corner, the side the walk is on).
    pub fn point_derivative(&self, u: f64) -> (Vector3<f64>, Vector3<f64>) {
        self.point_derivative_on(u, unit_circle(u))
    }

    /// [`Opening::point_derivative`] with `circle = unit_circle(u)` computed beforehand.
    pub fn point_derivative_on(&self, u: f64, circle: (f64, f64)) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            Opening::Ellipse { .. } | Opening::FourKnots { .. } => (
                Vector3::new(0.0, circle.0, 0.0),
                Vector3::new(0.0, 0.0, circle.1),
            ),
            Opening::Rectangle { a, b } => rectangle_point_derivative(a, b, u),
        }
    }

    /// Whether row-0 knot `c` of `n` knots is fixed on the opening.
    pub fn is_fixed(&self, c: usize, n: usize) -> bool {
        match self {
            Opening::FourKnots { .. } => four_knot_columns(n).contains(&c),
            _ => true,
        }
    }
}

/// `(cos 2πu, sin 2πu)`: the point of angular coordinate `u` (fraction of a turn) on the unit
/// circle, what the ellipse's point and derivatives are made of.
pub fn unit_circle(u: f64) -> (f64, f64) {
    let phi = 2.0 * PI * u;
    (phi.cos(), phi.sin())
}

/// Columns of the four attached knots: the nearest columns to u = 0, 1/4, 1/2, 3/4.
pub(crate) fn four_knot_columns(n: usize) -> [usize; 4] {
    let col = |q: usize| ((q * n) as f64 / 4.0).round() as usize % n;
    [col(0), col(1), col(2), col(3)]
}

/// Point at arc-length fraction `u` of the rectangle perimeter, starting at (a, 0) and turning
/// counter-clockwise in the (y, z) plane.
fn rectangle_point(a: f64, b: f64, u: f64) -> Vector3<f64> {
    let perimeter = 4.0 * (a + b);
    let mut s = u.rem_euclid(1.0) * perimeter;
    // Segments: right side up (length b), top (2a), left side (2b), bottom (2a), right side up (b).
    let (y, z);
    if s <= b {
        y = a;
        z = s;
    } else if {
        s -= b;
        s <= 2.0 * a
    } {
        y = a - s;
        z = b;
    } else if {
        s -= 2.0 * a;
        s <= 2.0 * b
    } {
        y = -a;
        z = b - s;
    } else if {
        s -= 2.0 * b;
        s <= 2.0 * a
    } {
        y = -a + s;
        z = -b;
    } else {
        s -= 2.0 * a;
        y = a;
        z = -b + s;
    }
    Vector3::new(0.0, y, z)
}

/// `(∂/∂a, ∂/∂b)` of [`rectangle_point`]: on each side the walk is linear in (a, b) through
/// the arc length `s = 4 (a + b) u` (`∂s/∂a = ∂s/∂b = 4u`) and the side's start.
fn rectangle_point_derivative(a: f64, b: f64, u: f64) -> (Vector3<f64>, Vector3<f64>) {
    let u = u.rem_euclid(1.0);
    let s = u * 4.0 * (a + b);
    let q = 4.0 * u;
    // (dy/da, dy/db, dz/da, dz/db) on each side, in the order of `rectangle_point`.
    let (ya, yb, za, zb) = if s <= b {
        (1.0, 0.0, q, q)
    } else if s - b <= 2.0 * a {
        (1.0 - q, 1.0 - q, 0.0, 1.0)
    } else if s - b - 2.0 * a <= 2.0 * b {
        (-1.0, 0.0, 2.0 - q, 2.0 - q)
    } else if s - 2.0 * a - 3.0 * b <= 2.0 * a {
        (q - 3.0, q - 3.0, 0.0, -1.0)
    } else {
        (1.0, 0.0, q - 4.0, q - 4.0)
    };
    (Vector3::new(0.0, ya, za), Vector3::new(0.0, yb, zb))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_derivatives_match_central_differences() {
        let h = 1e-6;
        for opening in [
            Opening::Ellipse { a: 0.8, b: 0.4 },
            Opening::Rectangle { a: 0.8, b: 0.4 },
            Opening::FourKnots { a: 0.6, b: 0.7 },
        ] {
            let (a, b) = opening.size();
            // Away from the rectangle's corners (u = 0.2 crosses none within ±h).
            for u in [0.03, 0.2, 0.37, 0.55, 0.71, 0.93] {
                let (da, db) = opening.point_derivative(u);
                let fa = (opening.with_size(a + h, b).point(u)
                    - opening.with_size(a - h, b).point(u))
                    / (2.0 * h);
                let fb = (opening.with_size(a, b + h).point(u)
                    - opening.with_size(a, b - h).point(u))
                    / (2.0 * h);
                // Piecewise linear (rectangle) or linear (ellipse) in (a, b): central
                // differences are exact up to rounding, ~1e-16 m / 1e-6 m.
                assert!((da - fa).norm() < 1e-9, "{opening:?} u = {u}: {da} vs {fa}");
                assert!((db - fb).norm() < 1e-9, "{opening:?} u = {u}: {db} vs {fb}");
            }
        }
    }

    #[test]
    fn rectangle_perimeter_walk_is_continuous_and_closed() {
        let r = Opening::Rectangle { a: 0.8, b: 0.4 };
        let p0 = r.point(0.0);
        assert!((p0 - Vector3::new(0.0, 0.8, 0.0)).norm() < 1e-15);
        let mut prev = p0;
        let steps = 4800;
        let step = 4.0 * (0.8 + 0.4) / steps as f64;
        for k in 1..=steps {
            let p = r.point(k as f64 / steps as f64);
            // Consecutive points are one arc-length step apart (corners shorten it; never longer).
            assert!((p - prev).norm() <= step * (1.0 + 1e-9));
            prev = p;
        }
        assert!((prev - p0).norm() < 1e-12);
        assert!((r.point(0.25 * 0.4 / 1.2 + 0.0) - Vector3::new(0.0, 0.8, 0.4)).norm() < 1e-12);
    }
}
