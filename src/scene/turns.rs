//! A warm step that turns the flow by more than one turn step (15°) is taken as a sequence of
//! turns inside the step, along the great circle from the current flow's direction to the
//! target's (speed and the other inputs in proportion), as the cold route through the axial
//! flow does (`cold.rs`): each turn at most [`TURN_STEP`], at most [`FINE_STEP`] where the
//! flow is more than [`FINE_FROM`] off the axis. The plain halving of the input change
//! (`continuation.rs`) interpolates the flow vectors instead, through slower flows and uneven
//! angles: on the FMU's 20×10 stress net the one step 0 → 90° failed that way (fmi2Discard
//! after 1,702 iterations in 10 sub-steps).

use super::cold::{followed_by, FINE_FROM, FINE_STEP, TURN_STEP};
use super::{Inputs, Progress, Scene, SceneError, SolveReport};
use nalgebra::{Unit, Vector3};
use std::time::Instant;

/// The flows of the turns from `from` to `to` (m/s), each with its fraction of the way (0, 1]
/// (the speed in proportion; the caller takes `to` itself for the last), or `None` where the turn is at most one
/// turn step, a flow is zero, or the two are opposite (no great circle between them; a
/// reversal is the opening mirror's, `opening_mirror.rs`).
fn turn_path(from: &Vector3<f64>, to: &Vector3<f64>) -> Option<Vec<(f64, Vector3<f64>)>> {
    let (d0, d1) = (Unit::try_new(*from, 1e-12)?, Unit::try_new(*to, 1e-12)?);
    let turn = d0.angle(&d1);
    if !(turn > TURN_STEP) {
        return None;
    }
    d0.try_slerp(&d1, 0.5, 1e-9)?;
    let (s0, s1) = (from.norm(), to.norm());
    let mut path = Vec::new();
    let mut t = 0.0_f64;
    while t < 1.0 {
        let off_axis = d0.slerp(&d1, t).x.clamp(-1.0, 1.0).acos();
        let step = if off_axis >= FINE_FROM - 1e-9 {
            FINE_STEP
        } else {
            // Not past the fine zone's edge in one coarse turn.
            TURN_STEP.min((FINE_FROM - off_axis).max(FINE_STEP))
        };
        t = (t + step / turn).min(1.0);
        path.push((t, d0.slerp(&d1, t).into_inner() * (s0 + (s1 - s0) * t)));
    }
    Some(path)
}

impl Scene {
    /// The warm step to `target` (path parameter `at`) as a sequence of turns, where the flow
    /// turns by more than one turn step; `None` where it does not (or there is no state to
    /// step from). On failure the scene is back at the equilibrium it held.
    pub(super) fn step_by_turns(
        &mut self,
        target: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
    ) -> Option<Result<SolveReport, SceneError>> {
        if !self.state.converged {
            return None;
        }
        let from = self.state.inputs;
        let path = turn_path(&from.flow, &target.flow)?;
        let from_at = self.history.last_at().unwrap_or(at);
        let start = Instant::now();
        let saved = self.state.clone();
        let mut total: Option<SolveReport> = None;
        for (t, flow) in path {
            // The last turn at the target exactly (a lerp at 1 may round off it).
            let inputs = if t < 1.0 {
                Inputs {
                    flow,
                    ..from.lerp(&target, t)
                }
            } else {
                target
            };
            let step_at = from_at + (at - from_at) * t;
            match self.equilibrate(inputs, step_at, progress, start) {
                Ok(report) => {
                    total = Some(match total {
                        Some(first) => followed_by(&first, report, start),
                        None => report,
                    })
                }
                Err(e) => {
                    // Back to the equilibrium before the step, its path restarted there.
                    let result = self.return_to(saved).and(Err(e));
                    self.forget_solver_history();
                    self.start_path_at(from_at);
                    return Some(result);
                }
            }
        }
        let total = total.expect("at least one turn");
        self.last_report = total;
        Some(Ok(total))
    }
}
