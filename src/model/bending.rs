//! Mesh-opening stiffness: the twines of a real knot resist the change of the angle between
//! them (FEMNET's mesh-opening stiffness, N·m/rad). At every mesh corner (two twines
//! consecutive around a knot, `net::Corner`) an energy `½ k_b (θ − θ0)² w(t_a) w(t_b)`, θ the
//! angle between the two twines, θ0 its value in the unloaded netting, `w` the fade of a slack
//! twine's bending in its chord's stretch `t` ([`fade`]: 1 taut, 0 below half its length);
//! summed over the corners. Corners at the cod-end node (a gathered rope, not a knot) are not
//! in the list. The formulas below are of the angle; the fade's terms follow by the product
//! rule (`corner_value_gradient`, `corner_stiffness`).
//!
//! With `a`, `b` the two twine vectors from the knot, `â = a/|a|`, `c = â·b̂`, `s = |â × b̂|`,
//! `θ = atan2(s, c)`, the in-plane unit vectors `u_a = (b̂ − c â)/s`, `u_b = (â − c b̂)/s` and the
//! corner's normal `n̂ = a × b / |a × b|`:
//! - `∂θ/∂a = −u_a/|a|`, `∂θ/∂b = −u_b/|b|`;
//! - `∂²θ/∂a² = (u_a âᵀ + â u_aᵀ)/|a|² + (c/s) n̂n̂ᵀ/|a|²`, the same in b,
//!   `∂²θ/∂a∂b = −n̂n̂ᵀ/(|a||b| s)`;
//! - the knot moves both vectors: `∂/∂x_knot = −∂/∂a − ∂/∂b`.
//!
//! The angle is not differentiable where the twines are parallel or opposite (s = 0: the plane
//! of the corner is undefined); such a corner contributes its energy but no force or stiffness
//! (`DEGENERATE_SINE`). The Hessian is exact elsewhere and may be indefinite where θ is far from
//! θ0 (Newton shifts it).

use crate::net::{Corner, Net};
use nalgebra::{Matrix3, Vector3};

/// Below this `sin θ` a corner is treated as straight (no direction to bend it in): far below
/// any corner of a solved net (1e-12 rad), above the rounding of `|â × b̂|` (~1e-16).
const DEGENERATE_SINE: f64 = 1e-12;

/// One corner, resolved against the net's twines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BentCorner {
    pub knot: usize,
    /// The far end of each twine.
    pub ends: [usize; 2],
    pub twines: [usize; 2],
    /// +1 when the twine runs from the knot (`x_b − x_a` points away from it), −1 otherwise.
    pub signs: [f64; 2],
    /// θ0, rad.
    pub rest_angle: f64,
    /// Rest length of each twine, m.
    pub rest_lengths: [f64; 2],
}

/// The mesh-opening stiffness of a net: its corners and `k_b`.
#[derive(Clone, Debug, PartialEq)]
pub struct KnotBending {
    stiffness: f64,
    corners: Vec<BentCorner>,
}

/// The angle of a corner and its derivatives with respect to the two twine vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CornerAngle {
    /// θ, rad.
    pub theta: f64,
    /// ∂θ/∂a, ∂θ/∂b, 1/m.
    pub da: Vector3<f64>,
    pub db: Vector3<f64>,
}

impl CornerAngle {
    /// θ and its gradient for twine vectors `a`, `b` (m); the gradient is None where the
    /// corner is straight or a twine has no length.
    pub fn of(a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, Option<CornerAngle>) {
        let (la, lb) = (a.norm(), b.norm());
        let cross = a.cross(b);
        let theta = cross.norm().atan2(a.dot(b));
        if !(la > 0.0 && lb > 0.0) {
            return (theta, None);
        }
        let (ua, ub) = (a / la, b / lb);
        let (c, s) = (ua.dot(&ub), cross.norm() / (la * lb));
        if s <= DEGENERATE_SINE {
            return (theta, None);
        }
        let angle = CornerAngle {
            theta,
            da: -(ub - ua * c) / (la * s),
            db: -(ua - ub * c) / (lb * s),
        };
        (theta, Some(angle))
    }

    /// `∂²θ/∂a²`, `∂²θ/∂a∂b` (rows a, columns b), `∂²θ/∂b²`, 1/m².
    pub fn second_derivatives(
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let (la, lb) = (a.norm(), b.norm());
        let (ua, ub) = (a / la, b / lb);
        let cross = a.cross(b);
        let s = cross.norm() / (la * lb);
        let c = ua.dot(&ub);
        let normal = cross / cross.norm();
        let nn = normal * normal.transpose();
        let in_plane_a = (ub - ua * c) / s;
        let in_plane_b = (ua - ub * c) / s;
        let aa =
            (in_plane_a * ua.transpose() + ua * in_plane_a.transpose() + nn * (c / s)) / (la * la);
        let bb =
            (in_plane_b * ub.transpose() + ub * in_plane_b.transpose() + nn * (c / s)) / (lb * lb);
        let ab = -nn / (la * lb * s);
        (aa, ab, bb)
    }
}

/// The 3×3 blocks of a corner's energy Hessian over its three nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CornerStiffness {
    /// `[a end, b end, knot]` × `[a end, b end, knot]`, each block (rows: first node), N/m.
    pub blocks: [[Matrix3<f64>; 3]; 3],
}

impl KnotBending {
    /// The corners of `net` with stiffness `k_b` (N·m/rad, finite and ≥ 0). Fails when a
    /// corner's twine does not exist or does not end at its knot.
    pub fn new(net: &Net, corners: &[Corner], stiffness: f64) -> Result<Self, String> {
        if !(stiffness.is_finite() && stiffness >= 0.0) {
            return Err(format!(
                "opening stiffness = {stiffness} N·m/rad; it must be finite and >= 0"
            ));
        }
        let resolved = corners
            .iter()
            .map(|corner| {
                let mut bent = BentCorner {
                    knot: corner.knot,
                    ends: [0; 2],
                    twines: corner.twines,
                    signs: [0.0; 2],
                    rest_angle: corner.rest_angle,
                    rest_lengths: [0.0; 2],
                };
                for (j, &t) in corner.twines.iter().enumerate() {
                    let twine = net
                        .twines
                        .get(t)
                        .ok_or_else(|| format!("corner at knot {}: no twine {t}", corner.knot))?;
                    bent.rest_lengths[j] = twine.rest_length;
                    (bent.ends[j], bent.signs[j]) = if twine.a == corner.knot {
                        (twine.b, 1.0)
                    } else if twine.b == corner.knot {
                        (twine.a, -1.0)
                    } else {
                        return Err(format!(
                            "corner at knot {}: twine {t} does not end there",
                            corner.knot
                        ));
                    };
                }
                Ok(bent)
            })
            .collect::<Result<_, String>>()?;
        Ok(KnotBending {
            stiffness,
            corners: resolved,
        })
    }

    /// Corners already resolved (ids of another numbering, e.g. one sector's), stiffness as
    /// checked by [`KnotBending::new`].
    pub(crate) fn with_corners(stiffness: f64, corners: Vec<BentCorner>) -> Self {
        KnotBending { stiffness, corners }
    }

    /// `k_b`, N·m/rad.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    pub(crate) fn corners(&self) -> &[BentCorner] {
        &self.corners
    }

    /// Whether the node map `image` (a symmetry of the net) maps every corner onto a corner
    /// with the same rest angle: its knot onto the other's knot and its two far ends onto the
    /// other's, in either order. Then the bending energy keeps the symmetry.
    pub fn is_mapped_by(&self, image: impl Fn(usize) -> usize) -> bool {
        let key =
            |knot: usize, [a, b]: [usize; 2], rest: f64| (knot, a.min(b), a.max(b), rest.to_bits());
        let mut own: Vec<_> = self
            .corners
            .iter()
            .map(|c| key(c.knot, c.ends, c.rest_angle))
            .collect();
        let mut mapped: Vec<_> = self
            .corners
            .iter()
            .map(|c| key(image(c.knot), c.ends.map(&image), c.rest_angle))
            .collect();
        own.sort_unstable();
        mapped.sort_unstable();
        own == mapped
    }

    /// The twine vectors from the knot of `corner`, m, given the net's twine vectors.
    pub(crate) fn arms(
        corner: &BentCorner,
        twine: impl Fn(usize) -> Vector3<f64>,
    ) -> [Vector3<f64>; 2] {
        [
            twine(corner.twines[0]) * corner.signs[0],
            twine(corner.twines[1]) * corner.signs[1],
        ]
    }

    /// The corner's energy `½ k_b (θ − θ0)² w(|a|/l_a) w(|b|/l_b)` for arms `a`, `b` (m), J.
    pub(crate) fn corner_energy(
        &self,
        corner: &BentCorner,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> f64 {
        let d = CornerAngle::of(a, b).0 - corner.rest_angle;
        let (fa, fb) = corner.fades(a, b);
        0.5 * self.stiffness * d * d * fa[0] * fb[0]
    }

    /// The corner's energy (J) and its gradient with respect to its arms (N); no gradient
    /// where the corner is straight (the angle has no direction to change in).
    pub(crate) fn corner_value_gradient(
        &self,
        corner: &BentCorner,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> (f64, Option<[Vector3<f64>; 2]>) {
        let (theta, angle) = CornerAngle::of(a, b);
        let d = theta - corner.rest_angle;
        let (fa, fb) = corner.fades(a, b);
        let k = self.stiffness;
        let energy = 0.5 * k * d * d * fa[0] * fb[0];
        let gradient = angle.map(|angle| {
            let moment = k * d * fa[0] * fb[0];
            let (ua, ub) = (a.normalize(), b.normalize());
            let half = 0.5 * k * d * d;
            [
                angle.da * moment + ua * (half * fa[1] * fb[0]),
                angle.db * moment + ub * (half * fa[0] * fb[1]),
            ]
        });
        (energy, gradient)
    }

    /// The corner's exact energy Hessian over `[a end, b end, knot]` for arms `a`, `b`; None
    /// where the corner is straight.
    pub(crate) fn corner_stiffness(
        &self,
        corner: &BentCorner,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> Option<CornerStiffness> {
        let (_, angle) = CornerAngle::of(a, b);
        let angle = angle?;
        let (taa, tab, tbb) = CornerAngle::second_derivatives(a, b);
        let k = self.stiffness;
        let d = angle.theta - corner.rest_angle;
        let (fa, fb) = corner.fades(a, b);
        let w = fa[0] * fb[0];
        // E = ½ k d² W, W = w_a w_b: ∇²E = k W (∇θ∇θᵀ + d ∇²θ) + k d (∇θ∇Wᵀ + ∇W∇θᵀ) + ½ k d² ∇²W.
        let (ua, ub) = (a.normalize(), b.normalize());
        let (la, lb) = (a.norm(), b.norm());
        let wa = ua * (fa[1] * fb[0]);
        let wb = ub * (fa[0] * fb[1]);
        let identity = Matrix3::identity();
        let waa =
            (ua * ua.transpose() * fa[2] + (identity - ua * ua.transpose()) * (fa[1] / la)) * fb[0];
        let wbb =
            (ub * ub.transpose() * fb[2] + (identity - ub * ub.transpose()) * (fb[1] / lb)) * fa[0];
        let wab = ua * ub.transpose() * (fa[1] * fb[1]);
        let half = 0.5 * k * d * d;
        let haa = (angle.da * angle.da.transpose() + taa * d) * (k * w)
            + (angle.da * wa.transpose() + wa * angle.da.transpose()) * (k * d)
            + waa * half;
        let hab = (angle.da * angle.db.transpose() + tab * d) * (k * w)
            + (angle.da * wb.transpose() + wa * angle.db.transpose()) * (k * d)
            + wab * half;
        let hbb = (angle.db * angle.db.transpose() + tbb * d) * (k * w)
            + (angle.db * wb.transpose() + wb * angle.db.transpose()) * (k * d)
            + wbb * half;
        let hba = hab.transpose();
        let ak = -haa - hab;
        let bk = -hba - hbb;
        let kk = haa + hab + hba + hbb;
        Some(CornerStiffness {
            blocks: [
                [haa, hab, ak],
                [hba, hbb, bk],
                [ak.transpose(), bk.transpose(), kk],
            ],
        })
    }

    /// The corner's nodes in the order of [`CornerStiffness::blocks`]: `[a end, b end, knot]`.
    pub(crate) fn corner_nodes(corner: &BentCorner) -> [usize; 3] {
        [corner.ends[0], corner.ends[1], corner.knot]
    }

    /// Adds `H v` (N per node), the change of the bending forces `∂E/∂x` when the nodes move by
    /// `v` (m per node), with the exact (possibly indefinite) corner Hessians at the twine
    /// vectors `twine(t)` (m); only to the nodes `keep` accepts.
    pub(crate) fn add_hessian_product(
        &self,
        twine: impl Fn(usize) -> Vector3<f64>,
        v: &[Vector3<f64>],
        keep: impl Fn(usize) -> bool,
        out: &mut [Vector3<f64>],
    ) {
        for corner in &self.corners {
            let [a, b] = Self::arms(corner, &twine);
            let Some(stiffness) = self.corner_stiffness(corner, &a, &b) else {
                continue;
            };
            let nodes = Self::corner_nodes(corner);
            for (p, &np) in nodes.iter().enumerate() {
                if keep(np) {
                    for (q, &nq) in nodes.iter().enumerate() {
                        out[np] += stiffness.blocks[p][q] * v[nq];
                    }
                }
            }
        }
    }

    /// Bending energy of the net at `positions` (m), J.
    pub fn energy(&self, net: &Net, positions: &[Vector3<f64>]) -> f64 {
        let twine = |t: usize| positions[net.twines[t].b] - positions[net.twines[t].a];
        self.corners
            .iter()
            .map(|corner| {
                let [a, b] = Self::arms(corner, twine);
                self.corner_energy(corner, &a, &b)
            })
            .sum()
    }

    /// Adds the bending energy's gradient `∂E/∂x` (N, per node) at `positions` (m) to `out`:
    /// minus the forces the knots' stiffness exerts.
    pub fn add_gradient(&self, net: &Net, positions: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let twine = |t: usize| positions[net.twines[t].b] - positions[net.twines[t].a];
        for corner in &self.corners {
            let [a, b] = Self::arms(corner, twine);
            if let (_, Some([ga, gb])) = self.corner_value_gradient(corner, &a, &b) {
                out[corner.ends[0]] += ga;
                out[corner.ends[1]] += gb;
                out[corner.knot] -= ga + gb;
            }
        }
    }
}

/// Below this fraction of its rest length a twine's chord carries no bending: see [`fade`].
const FADED: f64 = 0.5;

/// The weight `w(t)` of a corner's bending for an arm `arm` (m) of rest length `rest` (m),
/// `t = |arm| / rest`, and its first two derivatives in `|arm|` ([w, dw/d|arm|, d²w/d|arm|²]):
/// 1 for a taut twine (t ≥ 1), 0 below [`FADED`], the quintic smoothstep in between (C²). The
/// chord of a slack twine does not show the twine's direction at the knot, and a twine that
/// shrinks to nothing would otherwise make its corner's bending force (k_b over its length)
/// grow without bound (measured on a T90 sector at k_b = 1e-3 N·m/rad: knot bars at 1e-10 of
/// their length, 436 N against loads of 0.03 N a knot).
fn fade(arm: &Vector3<f64>, rest: f64) -> [f64; 3] {
    let t = arm.norm() / rest;
    if t >= 1.0 {
        return [1.0, 0.0, 0.0];
    }
    if t <= FADED {
        return [0.0, 0.0, 0.0];
    }
    let width = (1.0 - FADED) * rest;
    let s = (t - FADED) / (1.0 - FADED);
    let w = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    let dw = 30.0 * s * s * (1.0 - s) * (1.0 - s) / width;
    let ddw = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (width * width);
    [w, dw, ddw]
}

impl BentCorner {
    /// The fades ([`fade`]) of the corner's two arms `a`, `b` (m).
    fn fades(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> ([f64; 3], [f64; 3]) {
        (fade(a, self.rest_lengths[0]), fade(b, self.rest_lengths[1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn angle_and_gradient_of_a_right_angle() {
        let (a, b) = (Vector3::new(2.0, 0.0, 0.0), Vector3::new(0.0, 0.5, 0.0));
        let (theta, angle) = CornerAngle::of(&a, &b);
        assert!((theta - PI / 2.0).abs() < 1e-15);
        let angle = angle.unwrap();
        // Moving a's tip towards b by δ closes the angle by δ/|a|: ∂θ/∂a = −ŷ/2.
        assert!((angle.da - Vector3::new(0.0, -0.5, 0.0)).norm() < 1e-15);
        assert!((angle.db - Vector3::new(-2.0, 0.0, 0.0)).norm() < 1e-15);
        // Straight corners have no gradient.
        assert!(CornerAngle::of(&a, &(a * 3.0)).1.is_none());
        assert!(CornerAngle::of(&a, &(-a)).1.is_none());
    }
}
