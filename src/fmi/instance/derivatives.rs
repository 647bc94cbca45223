//! `fmi2GetDirectionalDerivative`: `dvUnknown = (∂outputs/∂inputs) dvKnown` at the current
//! equilibrium, by the implicit function theorem (`Scene::output_change`): a call solves the
//! tangents of the groups of its known inputs not solved yet at this equilibrium (flow,
//! opening, catch, flow.z) and keeps their columns of `d outputs / d inputs`; the answer is
//! the product of those columns with `dvKnown` (a master asking one known input per call pays
//! for each group once).
//!
//! Unknowns: the outputs that are smooth functions of the inputs (`codend.*`, `drag.*`,
//! `stretch.max`, `tension.max`, `net.length`, `net.maxRadius`, `catch.frontRadius`, `energy`;
//! the maxima through the twine or knot that is the maximum now; `profile.*` and
//! `catch.frontOpeningAngle`, from the same tangents: `Scene::shape_change`). Knowns: the Real
//! inputs.

use super::profile::{profile_station, Quantity};
use super::*;
use crate::scene::Inputs;

/// Where an output's derivative comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Unknown {
    /// Its entry in `OutputChange::values`.
    Summary(usize),
    /// A profile output: its quantity and (1-based) station.
    Station(Quantity, usize),
    CatchFrontOpeningAngle,
}

/// Where the output's derivative comes from, if it has one.
fn smooth(output: Output) -> Option<Unknown> {
    if let Some((quantity, station)) = profile_station(output) {
        return Some(Unknown::Station(quantity, station));
    }
    Some(Unknown::Summary(match output {
        Output::CodendX => 0,
        Output::CodendY => 1,
        Output::CodendZ => 2,
        Output::DragX => 3,
        Output::DragY => 4,
        Output::DragZ => 5,
        Output::StretchMax => 6,
        Output::TensionMax => 7,
        Output::NetLength => 8,
        Output::NetMaxRadius => 9,
        Output::CatchFrontRadius => 10,
        Output::Energy => 11,
        Output::CatchFrontOpeningAngle => return Some(Unknown::CatchFrontOpeningAngle),
        _ => return None,
    }))
}

impl Instance {
    /// `dv_unknown = Σ_j ∂unknown/∂known_j dv_known_j`.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let mut rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            let v = self.lookup(Kind::Real, vr)?;
            match v.role {
                Role::Output(o) => rows.push(smooth(o).ok_or_else(|| {
                    Failure::error(format!(
                        "{} is solver bookkeeping, not a smooth function of the inputs: it has \
                         no derivative (the unknowns are codend.*, drag.*, stretch.max, \
                         tension.max, net.length, net.maxRadius, catch.frontRadius, energy, \
                         profile.*, catch.frontOpeningAngle)",
                        v.name
                    ))
                })?),
                _ => {
                    return Err(Failure::error(format!(
                        "unknown {} is not an output: derivatives are of outputs",
                        v.name
                    )))
                }
            }
        }
        let mut change = Inputs {
            flow: Vector3::zeros(),
            opening_a: 0.0,
            opening_b: 0.0,
            blocked_meshes: 0.0,
        };
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.lookup(Kind::Real, vr)?;
            if !dv.is_finite() {
                return Err(Failure::error(format!(
                    "dvKnown for {} = {dv}: it must be finite",
                    v.name
                )));
            }
            match v.role {
                Role::Input(Input::FlowX) => change.flow.x += dv,
                Role::Input(Input::FlowY) => change.flow.y += dv,
                Role::Input(Input::FlowZ) => change.flow.z += dv,
                Role::Input(Input::OpeningA) => change.opening_a += dv,
                Role::Input(Input::OpeningB) => change.opening_b += dv,
                Role::Input(Input::CatchBlockedMeshes) => change.blocked_meshes += dv,
                _ => {
                    return Err(Failure::error(format!(
                        "known {} is not an input: derivatives are with respect to the inputs",
                        v.name
                    )))
                }
            }
        }
        if self.machine == Machine::StepFailed {
            return Err(Failure::error(
                "the last step was discarded: there is no equilibrium of the current inputs to \
                 differentiate (restore a saved FMU state first)",
            ));
        }
        if self.machine == Machine::InitializationMode {
            self.ensure_equilibrium().map_err(Failure::error)?;
        }
        let Some(built) = self.built.as_mut() else {
            return Err(Failure::error(
                "no equilibrium to differentiate: the initialisation failed",
            ));
        };
        let still = change.flow == Vector3::zeros()
            && change.opening_a == 0.0
            && change.opening_b == 0.0
            && change.blocked_meshes == 0.0;
        let failed = |e: crate::scene::SceneError| Failure::error(format!("no derivative: {e}"));
        let values = if still {
            [0.0; 12]
        } else {
            built.scene.output_change(&change).map_err(failed)?.values()
        };
        // The shape outputs' changes only when asked (the same kept columns).
        let wants_shape = rows.iter().any(|r| !matches!(r, Unknown::Summary(_)));
        let shape = if wants_shape && !still {
            Some(built.scene.shape_change(&change).map_err(failed)?)
        } else {
            None
        };
        let stations = self.profile_stations();
        for (slot, &row) in dv_unknown.iter_mut().zip(&rows) {
            *slot = match (row, &shape) {
                (Unknown::Summary(i), _) => values[i],
                (_, None) => 0.0,
                (Unknown::Station(quantity, station), Some(shape)) => shape
                    .station(stations, station)
                    .map_or(0.0, |s| quantity.of(&s)),
                (Unknown::CatchFrontOpeningAngle, Some(shape)) => shape.catch_front_opening_angle,
            };
        }
        Ok(fmi2Status::fmi2OK)
    }
}
