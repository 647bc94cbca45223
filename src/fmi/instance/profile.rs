//! The `profile.*` outputs: the shape of the net at `profile.stations` knot rows spread along
//! it (`Scene::station_shape`), computed from the current equilibrium's positions on each read
//! (a station is one knot row: cheap). Outputs of stations beyond `profile.stations`, and of a
//! net file (no knot rows), are 0.

use super::*;

impl Instance {
    /// The value of the profile output `output` (`profile.<quantity>[<station>]`).
    pub(super) fn profile_output(&self, output: Output) -> Value {
        let built = self.built.as_ref().expect("prepare_get checked");
        let name = output.variable().name;
        let (quantity, station) = name
            .strip_prefix("profile.")
            .and_then(|rest| rest.strip_suffix(']'))
            .and_then(|rest| rest.split_once('['))
            .and_then(|(q, s)| Some((q, s.parse::<usize>().ok()?)))
            .expect("profile outputs are named profile.<quantity>[<station>]");
        let stations =
            usize::try_from(self.integer(Parameter::ProfileStations.index())).unwrap_or(0);
        let Some(shape) = built.scene.station_shape(stations, station) else {
            return Value::Real(0.0);
        };
        Value::Real(match quantity {
            "x" => shape.x,
            "radius" => shape.radius,
            "openingAngle" => shape.opening_angle,
            other => unreachable!("no profile quantity {other}"),
        })
    }
}
