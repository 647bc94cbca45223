//! The shape of a generated cod-end's last equilibrium, row by row (`model::profile`): what the
//! CLI's `profile`, the FMU's `profile.*` outputs and `catch.frontOpeningAngle` report, and
//! their first-order change along a tangent (their directional derivatives).

use super::Scene;
use crate::model::{profile, profile_change, row_shape, station_rows, RowShape};
use nalgebra::Vector3;

/// First-order change of the shape outputs (units of [`RowShape`] and rad per unit input
/// change): every knot row's (empty for a net file) and the catch front's opening angle.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeChange {
    pub profile: Vec<RowShape>,
    pub catch_front_opening_angle: f64,
}

impl ShapeChange {
    /// No change, for `rows` knot rows.
    pub fn zero(rows: usize) -> Self {
        let still = RowShape {
            x: 0.0,
            radius: 0.0,
            opening_angle: 0.0,
        };
        ShapeChange {
            profile: vec![still; rows],
            catch_front_opening_angle: 0.0,
        }
    }

    /// `self += weight × other` (of the same net).
    pub fn add_scaled(&mut self, weight: f64, other: &ShapeChange) {
        for (row, o) in self.profile.iter_mut().zip(&other.profile) {
            row.x += weight * o.x;
            row.radius += weight * o.radius;
            row.opening_angle += weight * o.opening_angle;
        }
        self.catch_front_opening_angle += weight * other.catch_front_opening_angle;
    }

    /// The change of the row of station `station` (1-based) of `stations` (as
    /// [`Scene::station_shape`]); None outside 1..=`stations` or without rows.
    pub fn station(&self, stations: usize, station: usize) -> Option<RowShape> {
        if station == 0 || station > stations || self.profile.is_empty() {
            return None;
        }
        Some(self.profile[station_rows(self.profile.len(), stations)[station - 1]])
    }
}

impl Scene {
    /// The shape of the last equilibrium row by row (`model::profile`); empty for a net file.
    pub fn profile(&self) -> Vec<RowShape> {
        self.geometry
            .codend()
            .map_or_else(Vec::new, |codend| profile(codend, &self.state.positions))
    }

    /// The shape of the knot row of station `station` (1-based) of `stations` spread along the
    /// net (`model::station_rows`) at the last equilibrium; `None` for a station outside
    /// 1..=`stations` or a net file (no knot rows).
    pub fn station_shape(&self, stations: usize, station: usize) -> Option<RowShape> {
        let codend = self.geometry.codend()?;
        if station == 0 || station > stations {
            return None;
        }
        let row = station_rows(codend.knot_rows(), stations)[station - 1];
        Some(row_shape(codend, &self.state.positions, row))
    }

    /// The first-order change of the shape outputs at the equilibrium `x` when the knots move
    /// by `dx` (m) and the blocked meshes by `d_blocked`. The catch front's angle is piecewise
    /// linear in the meshes (blended between whole rows); at a whole number, the slope towards
    /// more catch (as the front radius's).
    pub(super) fn shape_change_along(
        &self,
        x: &[Vector3<f64>],
        dx: &[Vector3<f64>],
        d_blocked: f64,
    ) -> ShapeChange {
        let Some(codend) = self.geometry.codend() else {
            return ShapeChange::zero(0);
        };
        let rows = profile_change(codend, x, dx);
        let blocked = self.state.inputs.blocked_meshes;
        let mut front = 0.0;
        if blocked > 0.0 {
            let (near, far, fraction) = codend.catch_front(blocked);
            let angle = |r: usize| {
                if r >= codend.knot_rows() {
                    0.0
                } else {
                    row_shape(codend, x, r).opening_angle
                }
            };
            let moved = |r: usize| rows.get(r).map_or(0.0, |s| s.opening_angle);
            let ahead = if fraction > 0.0 {
                far
            } else {
                codend.catch_front(blocked + 1.0).0
            };
            front = moved(near) * (1.0 - fraction)
                + moved(far) * fraction
                + (angle(ahead) - angle(near)) * d_blocked;
        }
        ShapeChange {
            profile: rows,
            catch_front_opening_angle: front,
        }
    }

    /// Mean opening angle of the meshes of the catch front's knot row at the last equilibrium,
    /// rad, blended between the fronts of ⌊n⌋ and ⌈n⌉ blocked meshes like the front radius; 0
    /// without a catch or for a net file.
    pub fn catch_front_opening_angle(&self) -> f64 {
        let Some(codend) = self.geometry.codend() else {
            return 0.0;
        };
        let blocked = self.state.inputs.blocked_meshes;
        if !(blocked > 0.0) {
            return 0.0;
        }
        let (near, far, fraction) = codend.catch_front(blocked);
        let angle = |r: usize| {
            if r >= codend.knot_rows() {
                0.0
            } else {
                row_shape(codend, &self.state.positions, r).opening_angle
            }
        };
        if fraction > 0.0 {
            angle(near) * (1.0 - fraction) + angle(far) * fraction
        } else {
            angle(near)
        }
    }
}
