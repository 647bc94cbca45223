//! The mirror in the opening's plane: x → −x, every knot its own image. Where the opening lies
//! in the plane x = 0 and the loads are mirror images of each other
//! ([`Scene::keeps_the_opening_mirror`]), the mirror image of an equilibrium at a flow `U` is
//! an equilibrium at the mirrored flow, with the same residual: negating x is exact, and every
//! force is built from differences and products that change sign with it or not at all. A
//! flow that runs back through the opening (a negative x component) is then solved as the
//! mirrored flow, which runs into the net: reversed flow is the axial one (the circle's guess
//! its equilibrium), a yaw θ > 90° the yaw 180° − θ. Cold starts (`cold.rs`) and warm steps
//! ([`Scene::step_from_the_mirror_image`]) both go this way; the report says so
//! (`SolveReport::reflected`).

use super::symmetry::{largest, ROUNDING};
use super::{Inputs, Progress, Scene, SceneError, SolveReport, Symmetry};
use nalgebra::Vector3;
use std::time::Instant;

/// `v` mirrored in the opening's plane x = 0.
pub(super) fn mirrored_in_x(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v.x, v.y, v.z)
}

/// `inputs` with the flow mirrored in the opening's plane.
fn mirrored_inputs(inputs: &Inputs) -> Inputs {
    Inputs {
        flow: mirrored_in_x(&inputs.flow),
        ..*inputs
    }
}

impl Scene {
    /// Whether the mirror in the opening's plane maps an equilibrium at `inputs` with its flow
    /// mirrored onto one at `inputs`: the fixed knots in the plane x = 0 and the loads mirror
    /// images of each other, compared at `shape` (m per node) and at its mirror image. The
    /// twines' law and the knots' bending (unsigned angles) are unchanged by any mirror; the
    /// paper's loads and Morison drag are built from the flow and the twines' directions and
    /// keep it; the catch does not (its pressure's side is set by the winding of the faces,
    /// which a mirror reverses), nor do a net file's own loads with an x component.
    pub(super) fn keeps_the_opening_mirror(
        &mut self,
        inputs: &Inputs,
        shape: &[Vector3<f64>],
    ) -> bool {
        let net = self.geometry.net();
        let extent = largest(net.nodes.iter());
        let in_the_plane = (0..net.nodes.len())
            .filter(|&i| net.fixed[i])
            .all(|i| net.nodes[i].x.abs() <= ROUNDING * extent);
        if !in_the_plane {
            return false;
        }
        let image: Vec<Vector3<f64>> = shape.iter().map(mirrored_in_x).collect();
        let mut at_the_image = vec![Vector3::zeros(); shape.len()];
        let loaded = self
            .loads
            .at(&self.geometry, shape, inputs, &mut self.node_loads)
            .is_ok()
            && self
                .loads
                .at(
                    &self.geometry,
                    &image,
                    &mirrored_inputs(inputs),
                    &mut at_the_image,
                )
                .is_ok();
        let f = &self.node_loads;
        let scale = largest(f.iter());
        loaded
            && f.iter()
                .zip(&at_the_image)
                .all(|(f, g)| (f - mirrored_in_x(g)).norm() <= ROUNDING * scale)
    }

    /// Replaces the state by its mirror image (the positions mirrored, the fixed knots where
    /// the opening has them; the flow mirrored; the outputs of the image), a new epoch. What the
    /// solver kept (factorisations, the predictor's path) was of the other image and is
    /// dropped; the path restarts at the image. Converged if the state was and the image's
    /// residual from absolute positions meets the tolerance of its inputs.
    fn take_the_mirror_image(&mut self) -> Result<(), SceneError> {
        let at = self.history.last_at();
        self.forget_solver_history();
        let net = self.geometry.net();
        let image: Vec<Vector3<f64>> = self
            .state
            .positions
            .iter()
            .zip(net.fixed.iter().zip(&net.nodes))
            .map(|(p, (&fixed, on_the_opening))| {
                if fixed {
                    *on_the_opening
                } else {
                    mirrored_in_x(p)
                }
            })
            .collect();
        let inputs = mirrored_inputs(&self.state.inputs);
        self.state.positions = image;
        self.state.inputs = inputs;
        self.tolerance = self.step_tolerance(&inputs)?;
        let image = std::mem::take(&mut self.state.positions);
        let outputs = self.outputs_for(&image, &inputs);
        self.state.positions = image;
        let outputs = outputs?;
        self.state.converged &= outputs.residual <= self.tolerance;
        if self.state.converged {
            self.history.push(
                at.unwrap_or(0.0),
                inputs,
                &self.state.positions,
                outputs.slack_twines,
            );
        }
        self.state.outputs = Some(outputs);
        self.epoch += 1;
        Ok(())
    }

    /// The cold solve at `inputs` (a flow back through the opening) as the cold solve of the
    /// mirrored flow, mirrored back; the scene's state is the guess at `inputs`. `None` where
    /// the mirror does not hold or that solve did not converge (the state is then the guess
    /// again, for the other routes).
    pub(super) fn cold_through_the_mirrored_flow(
        &mut self,
        inputs: Inputs,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<Option<SolveReport>, SceneError> {
        let shape = std::mem::take(&mut self.state.positions);
        let keeps = self.keeps_the_opening_mirror(&inputs, &shape);
        self.state.positions = shape;
        if !keeps {
            return Ok(None);
        }
        let guess = self.state.clone();
        self.guess_at(&mirrored_inputs(&inputs), start)?;
        let routed = self.equilibrate_cold(progress, start).and_then(|first| {
            self.take_the_mirror_image()?;
            if self.state.converged {
                Ok(SolveReport {
                    residual: self.outputs().residual,
                    seconds: start.elapsed().as_secs_f64(),
                    ..first
                })
            } else {
                let second = self.equilibrate(inputs, 0.0, progress, start)?;
                Ok(super::cold::followed_by(&first, second, start))
            }
        });
        match routed {
            Ok(report) => {
                self.last_report = SolveReport {
                    reflected: true,
                    ..report
                };
                Ok(Some(self.last_report))
            }
            Err(e) => {
                self.return_to(guess)?;
                self.history.clear();
                match e {
                    SceneError::NotConverged(_) => Ok(None),
                    e => Err(e),
                }
            }
        }
    }

    /// A warm step to `target` from the mirror image of the current equilibrium, where that is
    /// nearer: the target's flow nearer the mirrored flow than the current one (it crossed the
    /// opening's plane), the mirror kept (`solver.symmetry` auto, the state converged,
    /// [`Scene::keeps_the_opening_mirror`]). `None` where it is not taken. On failure the
    /// scene is back at the equilibrium it held, as after any failed step.
    pub(super) fn step_from_the_mirror_image(
        &mut self,
        target: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
    ) -> Option<Result<SolveReport, SceneError>> {
        let flow = self.state.inputs.flow;
        let nearer = (mirrored_in_x(&flow) - target.flow).norm() < (flow - target.flow).norm();
        if !(nearer && self.state.converged && self.settings.symmetry == Symmetry::Auto) {
            return None;
        }
        let (inputs, shape) = (self.state.inputs, std::mem::take(&mut self.state.positions));
        let keeps = self.keeps_the_opening_mirror(&inputs, &shape);
        self.state.positions = shape;
        if !keeps {
            return None;
        }
        let start = Instant::now();
        let saved = self.state.clone();
        let result = match self.take_the_mirror_image() {
            Ok(()) if self.state.converged => self.equilibrate(target, at, progress, start),
            // An image that is not an equilibrium to the tolerance: the step from the state.
            Ok(()) => {
                self.forget_solver_history();
                return self.return_to(saved).err().map(Err);
            }
            Err(e) => Err(e),
        };
        Some(match result {
            Ok(report) => {
                self.last_report = SolveReport {
                    reflected: true,
                    ..report
                };
                Ok(self.last_report)
            }
            Err(e) => {
                // The kept factorisations and path were of the image.
                self.forget_solver_history();
                self.return_to(saved).and(Err(e))
            }
        })
    }
}
