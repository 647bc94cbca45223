//! The `profile.*` outputs: the shape of the net at `profile.stations` knot rows spread along
//! it (`Scene::station_shape`), computed from the current equilibrium's positions on each read
//! (a station is one knot row: cheap). Outputs of stations beyond `profile.stations`, and of a
//! net file (no knot rows), are 0.

use super::*;
use crate::model::RowShape;

/// What a profile output reports of its station's row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Quantity {
    X,
    Radius,
    OpeningAngle,
}

impl Quantity {
    /// This quantity of `shape` (a row's shape or its change).
    pub(super) fn of(self, shape: &RowShape) -> f64 {
        match self {
            Quantity::X => shape.x,
            Quantity::Radius => shape.radius,
            Quantity::OpeningAngle => shape.opening_angle,
        }
    }
}

/// The quantity and the (1-based) station of a profile output, None for another output.
pub(super) fn profile_station(output: Output) -> Option<(Quantity, usize)> {
    let name = output.variable().name;
    let (quantity, station) = name
        .strip_prefix("profile.")?
        .strip_suffix(']')?
        .split_once('[')?;
    let quantity = match quantity {
        "x" => Quantity::X,
        "radius" => Quantity::Radius,
        "openingAngle" => Quantity::OpeningAngle,
        _ => return None,
    };
    Some((quantity, station.parse().ok()?))
}

impl Instance {
    /// The number of profile stations (the `profile.stations` parameter).
    pub(super) fn profile_stations(&self) -> usize {
        usize::try_from(self.integer(Parameter::ProfileStations.index())).unwrap_or(0)
    }

    /// The value of the profile output `output` (`profile.<quantity>[<station>]`).
    pub(super) fn profile_output(&self, output: Output) -> Value {
        let built = self.built.as_ref().expect("prepare_get checked");
        let (quantity, station) = profile_station(output)
            .expect("profile outputs are named profile.<quantity>[<station>]");
        let shape = built.scene.station_shape(self.profile_stations(), station);
        Value::Real(shape.map_or(0.0, |s| quantity.of(&s)))
    }
}
