//! Generator of cod-ends: the diamond (T0) net of the paper and the other mesh families
//! (`MeshType`: T90, square), each with the exact convention of its file (`diamond.rs`,
//! `t90.rs`, `square.rs`; summary in `mesh.rs`). Row 0 is the opening, on the curve Γ in the plane
//! x = 0 (see [`Opening`]); the flow goes +x.
//!
//! The node positions of the generated net are the initial configuration: a slightly stretched
//! cone from the opening to an apex on the x axis (the paper's start), see [`Codend::cone`].

use super::mesh::{Corner, Face, MeshType};
use super::opening::unit_circle;
use super::{Net, NetError, Opening, Twine};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Stretch of the twines of the initial cone: slightly taut so that every twine carries tension
/// and the first Newton step sees stiffness everywhere.
pub const CONE_STRETCH: f64 = 1.0005;

/// Size of a generated cod-end (any [`MeshType`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CodendSpec {
    /// Meshes around the circumference (N), ≥ 3.
    pub meshes_around: usize,
    /// Meshes along the net (M), ≥ 1.
    pub meshes_along: usize,
    /// Mesh side = twine rest length, m (l0), finite and > 0.
    pub mesh_side: f64,
}

impl CodendSpec {
    /// The paper's North Sea cod-end: 100 meshes around, 52 long, 0.05 m mesh side.
    pub fn paper() -> Self {
        CodendSpec {
            meshes_around: 100,
            meshes_along: 52,
            mesh_side: 0.05,
        }
    }

    /// Number of knot rows of the diamond net, `2M` (the cod-end node not counted; other
    /// families: [`MeshType::rows`]).
    pub fn rows(&self) -> usize {
        2 * self.meshes_along
    }

    /// Largest circular opening radius the net can reach with unstretched twines, m: the
    /// radius at which neighbouring opening knots are `2 l0` apart, `l0 / sin(π/N)` (≈ N l0/π,
    /// 0.6 % more at N = 16); [`Codend::new`] refuses larger openings. For the diamond net;
    /// other families: [`MeshType::max_opening_radius`].
    pub fn max_radius(&self) -> f64 {
        self.mesh_side / (PI / self.meshes_around as f64).sin()
    }

    fn validate(&self) -> Result<(), NetError> {
        if self.meshes_around < 3 {
            return Err(NetError::Empty(format!(
                "meshes around = {}; at least 3 are needed",
                self.meshes_around
            )));
        }
        if self.meshes_along < 1 {
            return Err(NetError::Empty(format!(
                "meshes along = {}; at least 1 is needed",
                self.meshes_along
            )));
        }
        if !(self.mesh_side.is_finite() && self.mesh_side > 0.0) {
            return Err(NetError::BadLength {
                twine: 0,
                length: self.mesh_side,
            });
        }
        let nodes = 2usize
            .checked_mul(self.meshes_along)
            .and_then(|v| v.checked_mul(self.meshes_around));
        match nodes {
            Some(n) if n <= 50_000_000 => Ok(()),
            _ => Err(NetError::Inconsistent(format!(
                "{} x {} meshes is too large a net",
                self.meshes_around, self.meshes_along
            ))),
        }
    }
}

/// A generated cod-end: the net plus the per-knot data the loads and outputs need.
#[derive(Clone, Debug, PartialEq)]
pub struct Codend {
    pub spec: CodendSpec,
    /// The netting: diamond (T0), T90 or square.
    pub mesh: MeshType,
    pub opening: Opening,
    /// Nodes, twines, fixed flags; positions are the initial cone.
    pub net: Net,
    /// Angular coordinate u of each knot (fraction of a turn); 0 for the cod-end node.
    pub angle: Vec<f64>,
    /// `unit_circle(angle)` of each knot: its point and derivatives on an elliptic opening
    /// without trigonometry at every change of the opening's size.
    circle: Vec<(f64, f64)>,
    /// Id of the cod-end node (the last node).
    pub codend_node: usize,
    /// The mesh corners (pairs of twines consecutive around a knot), see [`Corner`].
    pub corners: Vec<Corner>,
    /// `cos 2πΔu` of the twines between consecutive rows (for the cone).
    row_chord_cos: f64,
}

impl Codend {
    /// Builds the diamond (T0) cod-end with its opening, its initial cone configuration and
    /// its fixed knots. Fails on bad sizes and on an opening the net cannot reach.
    pub fn new(spec: CodendSpec, opening: Opening) -> Result<Self, NetError> {
        Self::with_mesh(spec, MeshType::Diamond, opening)
    }

    /// Builds the cod-end of netting `mesh` (same contract as [`Codend::new`]).
    pub fn with_mesh(spec: CodendSpec, mesh: MeshType, opening: Opening) -> Result<Self, NetError> {
        spec.validate()?;
        mesh.validate()?;
        opening.validate()?;
        let per_row = spec.meshes_around * mesh.knots_per_column();
        let rows = mesh.rows(&spec);
        match rows.checked_mul(per_row) {
            Some(knots) if knots <= 50_000_000 => {}
            _ => {
                return Err(NetError::Inconsistent(format!(
                    "{} x {} {} meshes is too large a net",
                    spec.meshes_around,
                    spec.meshes_along,
                    mesh.name()
                )))
            }
        }
        let layout = mesh.layout(&spec);
        let codend_node = rows * per_row;
        let twines = layout
            .twines
            .iter()
            .map(|&(a, b, rest_length)| Twine { a, b, rest_length })
            .collect();
        let mut fixed = vec![false; codend_node + 1];
        for (k, flag) in fixed.iter_mut().enumerate().take(per_row) {
            *flag = opening.is_fixed(k / mesh.knots_per_column(), spec.meshes_around);
        }
        let mut codend = Codend {
            spec,
            mesh,
            opening,
            net: Net {
                nodes: Vec::new(),
                twines,
                fixed,
                loads: None,
            },
            circle: layout.angle.iter().map(|&u| unit_circle(u)).collect(),
            angle: layout.angle,
            codend_node,
            corners: layout.corners,
            row_chord_cos: layout.row_chord_cos,
        };
        codend.check_reach(&opening)?;
        codend.net.nodes = codend.cone(CONE_STRETCH);
        codend.net.validate()?;
        Ok(codend)
    }

    /// Changes the opening's size (same shape): validates it, checks the net can reach it, and
    /// moves the fixed knots of the initial configuration onto it. Unchanged on error.
    pub fn set_opening(&mut self, opening: Opening) -> Result<(), NetError> {
        if std::mem::discriminant(&opening) != std::mem::discriminant(&self.opening) {
            return Err(NetError::BadOpening(format!(
                "the opening shape cannot change from {:?} to {:?}",
                self.opening, opening
            )));
        }
        opening.validate()?;
        self.check_reach(&opening)?;
        self.opening = opening;
        for k in 0..self.knots_per_row() {
            if self.net.fixed[k] {
                self.net.nodes[k] = opening.point_on(self.angle[k], self.circle[k]);
            }
        }
        Ok(())
    }

    /// Knot rows (the cod-end node not counted): `2M` for diamond and T90, `M` for square.
    pub fn knot_rows(&self) -> usize {
        self.mesh.rows(&self.spec)
    }

    /// Knots per row: `N`, or `2N` for T90 (both ends of each knot bar).
    pub fn knots_per_row(&self) -> usize {
        self.spec.meshes_around * self.mesh.knots_per_column()
    }

    /// The knot ids of row `r`.
    pub fn row_knots(&self, r: usize) -> std::ops::Range<usize> {
        let per_row = self.knots_per_row();
        r * per_row..(r + 1) * per_row
    }

    /// Row of node `i` (the number of rows for the cod-end node).
    pub fn row(&self, i: usize) -> usize {
        i / self.knots_per_row()
    }

    /// Mesh column of node `i` (0 for the cod-end node): the net is invariant under the rotation
    /// by `2π/N` that takes column `c` to `c + 1`.
    pub fn column(&self, i: usize) -> usize {
        if i == self.codend_node {
            0
        } else {
            (i % self.knots_per_row()) / self.mesh.knots_per_column()
        }
    }

    /// The catch front of `blocked` meshes (counted from the cod-end, `0 ≤ blocked ≤ M`): the
    /// knot rows `rows − n·(rows per mesh)` of `n = ⌊blocked⌋` and `⌈blocked⌉` meshes and the
    /// weight of the second (the fraction of `blocked`). A row equal to the number of rows is
    /// the cod-end node (no catch).
    pub fn catch_front(&self, blocked: f64) -> (usize, usize, f64) {
        let rows = self.knot_rows();
        let whole = blocked.floor();
        let front = |m: f64| rows.saturating_sub(self.mesh.rows_per_mesh() * (m as usize));
        (front(whole), front(blocked.ceil()), blocked - whole)
    }

    /// The netting faces behind knot row `front` (the loaded surface of a catch whose front is
    /// that row), bounded by the row's polygon and closed at the cod-end node.
    pub fn faces_behind(&self, front: usize) -> Vec<Face> {
        self.mesh.faces_behind(&self.spec, front)
    }

    /// Unit lift direction of node `i`: `normalize(Γ(u))`, the direction in the opening plane of
    /// the knot's point on the opening curve; zero for the cod-end node (drag only).
    pub fn radial_direction(&self, i: usize) -> Vector3<f64> {
        if i == self.codend_node {
            return Vector3::zeros();
        }
        self.point_of(i)
            .try_normalize(0.0)
            .unwrap_or_else(Vector3::zeros)
    }

    /// Change of node `i`'s prescribed opening position per change `(da, db)` of the opening
    /// size, m (zero for a free node).
    pub fn opening_motion(&self, i: usize, da: f64, db: f64) -> Vector3<f64> {
        if !self.net.fixed[i] {
            return Vector3::zeros();
        }
        let (pa, pb) = self.point_derivative_of(i);
        pa * da + pb * db
    }

    /// Change of node `i`'s lift direction [`Codend::radial_direction`] per change `(da, db)`
    /// of the opening size: `(I − r̂ r̂ᵀ) dΓ / |Γ|`, 1/m · m.
    pub fn radial_motion(&self, i: usize, da: f64, db: f64) -> Vector3<f64> {
        if i == self.codend_node {
            return Vector3::zeros();
        }
        let g = self.point_of(i);
        let norm = g.norm();
        if norm == 0.0 {
            return Vector3::zeros();
        }
        let r = g / norm;
        let (pa, pb) = self.point_derivative_of(i);
        let dg = pa * da + pb * db;
        (dg - r * r.dot(&dg)) / norm
    }

    /// Node `i`'s point on the opening curve, `Γ(u_i)` (m).
    fn point_of(&self, i: usize) -> Vector3<f64> {
        self.opening.point_on(self.angle[i], self.circle[i])
    }

    /// `(∂Γ/∂a, ∂Γ/∂b)` at node `i`'s angular coordinate (m/m).
    fn point_derivative_of(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.opening
            .point_derivative_on(self.angle[i], self.circle[i])
    }

    /// Mean distance of the row-0 knots from the axis, m: the radius of the equivalent circle.
    pub fn mean_opening_radius(&self) -> f64 {
        let per_row = self.knots_per_row();
        (0..per_row).map(|k| self.point_of(k).norm()).sum::<f64>() / per_row as f64
    }

    /// The opening knots' prescribed positions: row 0 on Γ (free four-knot knots included).
    pub fn opening_positions(&self) -> Vec<Vector3<f64>> {
        (0..self.knots_per_row())
            .map(|k| self.point_of(k))
            .collect()
    }

    /// The paper's "slightly stretched cone": row r is the opening curve scaled by
    /// `1 - r/R` (R knot rows), at an axial position such that the twines between rows of the
    /// equivalent circular cone (the mean opening radius) have stretch `stretch`; the cod-end
    /// node is the apex.
    pub fn cone(&self, stretch: f64) -> Vec<Vector3<f64>> {
        let rows = self.knot_rows();
        let r0 = self.mean_opening_radius();
        let reach = stretch * self.spec.mesh_side;
        let scale = |r: usize| 1.0 - r as f64 / rows as f64;
        let mut x = vec![0.0; rows + 1];
        for r in 0..rows {
            let (ra, rb) = (r0 * scale(r), r0 * scale(r + 1));
            let chord2 = if r + 1 < rows {
                ra * ra + rb * rb - 2.0 * ra * rb * self.row_chord_cos
            } else {
                ra * ra
            };
            x[r + 1] = x[r] + (reach * reach - chord2).max(0.0).sqrt();
        }
        let mut nodes = Vec::with_capacity(self.codend_node + 1);
        for r in 0..rows {
            for i in self.row_knots(r) {
                let mut p = self.point_of(i) * scale(r);
                p.x = x[r];
                nodes.push(p);
            }
        }
        nodes.push(Vector3::new(x[rows], 0.0, 0.0));
        nodes
    }

    /// Refuses an opening whose neighbouring fixed knots are further apart than the chain of
    /// unstretched twines between them can reach (`MeshType::row0_reach` summed over the row-0
    /// knots between them).
    fn check_reach(&self, opening: &Opening) -> Result<(), NetError> {
        let per_row = self.knots_per_row();
        let steps = self.mesh.row0_reach(&self.spec);
        let fixed: Vec<usize> = (0..per_row).filter(|&k| self.net.fixed[k]).collect();
        for (j, &k1) in fixed.iter().enumerate() {
            let k2 = fixed[(j + 1) % fixed.len()];
            let span = if k2 > k1 { k2 - k1 } else { k2 + per_row - k1 };
            let q = steps.len();
            let whole: f64 = steps.iter().sum::<f64>() * (span / q) as f64;
            let reach = whole + (k1..k1 + span % q).map(|k| steps[k % q]).sum::<f64>();
            let gap = (opening.point_on(self.angle[k2], self.circle[k2])
                - opening.point_on(self.angle[k1], self.circle[k1]))
            .norm();
            if gap > reach {
                return Err(NetError::Unreachable {
                    gap,
                    reach,
                    first_knot: k1,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_net_has_the_documented_counts() {
        let c = Codend::new(CodendSpec::paper(), Opening::paper_circle()).unwrap();
        assert_eq!(c.net.nodes.len(), 10_401);
        assert_eq!(c.net.twines.len(), 20_800);
        assert_eq!(c.net.free_count(), 10_301);
        let at_codend = c.net.twines.iter().filter(|t| t.b == c.codend_node).count();
        assert_eq!(at_codend, 200);
    }

    #[test]
    fn four_knots_fix_only_four() {
        let c = Codend::new(CodendSpec::paper(), Opening::FourKnots { a: 0.8, b: 0.8 }).unwrap();
        assert_eq!(c.net.nodes.len() - c.net.free_count(), 4);
        assert!(c.net.fixed[0] && c.net.fixed[25] && c.net.fixed[50] && c.net.fixed[75]);
    }

    #[test]
    fn unreachable_opening_is_refused() {
        let too_big = CodendSpec::paper().max_radius() * 1.01;
        let e = Codend::new(
            CodendSpec::paper(),
            Opening::paper_circle().with_size(too_big, too_big),
        );
        assert!(matches!(e, Err(NetError::Unreachable { .. })), "{e:?}");
        assert!(Codend::new(
            CodendSpec::paper(),
            Opening::paper_circle().with_size(1.5, 1.5)
        )
        .is_ok());
    }
}
