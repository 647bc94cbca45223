//! The shape of a generated cod-end's last equilibrium, row by row (`model::profile`): what the
//! CLI's `profile`, the FMU's `profile.*` outputs and `catch.frontOpeningAngle` report.

use super::Scene;
use crate::model::{profile, row_shape, station_rows, RowShape};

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
