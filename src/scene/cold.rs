//! The cold solve: from the initial guess at the scene's inputs, or — where the guess on the
//! opening is far from the equilibrium and the guess on a circle is not
//! (`NetGeometry::round_start_radius`: a T90 net without knot bending on an ellipse) — first
//! the equilibrium on that circle, then a warm step to the opening. Measured with
//! `codend solve` on a 20×10 T90 net (0.1 m meshes) at 0.4 × 0.3 m under the paper's law at
//! 1 m/s: 256 Newton iterations, 1.0 s → 32, 0.09 s (under Morison drag 496 → 26); on the
//! benchmark's 50×13 T90 net 329 → 303 iterations (4.6 → 3.2 s). A route that fails hands
//! over to the direct solve from the guess, within the same time budget.

use super::{ColdStart, Inputs, Scene, SceneError, SolveReport};
use crate::solver::Progress;
use std::time::Instant;

impl Scene {
    /// The first equilibrium of the scene's inputs from the guess in `self.state` (the scene
    /// as built); its time and time budget count from `start`.
    pub(super) fn equilibrate_cold(
        &mut self,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        let inputs = self.state.inputs;
        let route = match self.settings.cold_start {
            ColdStart::Auto => self.geometry.round_start_radius(),
            ColdStart::Direct => None,
        };
        if let Some(radius) = route {
            let guess = self.state.clone();
            match self.through_the_circle(inputs, radius, progress, start) {
                Ok(report) => return Ok(report),
                Err(SceneError::NotConverged(_)) => {
                    // Back to the guess on the opening, for the direct solve.
                    self.geometry
                        .set_opening_size(inputs.opening_a, inputs.opening_b)?;
                    self.state = guess;
                    self.history.clear();
                    self.epoch += 1;
                }
                Err(e) => return Err(e),
            }
        }
        self.equilibrate(inputs, 0.0, progress, start)
    }

    /// The equilibrium on the circle of `radius` from its own guess, then the warm step to
    /// `inputs`; the report counts both solves.
    fn through_the_circle(
        &mut self,
        inputs: Inputs,
        radius: f64,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        let circle = Inputs {
            opening_a: radius,
            opening_b: radius,
            ..inputs
        };
        self.geometry.set_opening_size(radius, radius)?;
        let catch = self.loads.catch_at(&self.geometry, &circle)?;
        self.state.positions = self.geometry.initial_positions(
            self.energy.law(),
            &self.loads.model,
            catch.as_ref().map(|(r, p)| (r, *p)),
            circle.flow,
            super::budget::deadline(&self.settings, start),
        );
        self.state.inputs = circle;
        let first = self.equilibrate(circle, 0.0, progress, start)?;
        let second = self.equilibrate(inputs, 0.0, progress, start)?;
        let total = SolveReport {
            iterations: first.iterations + second.iterations,
            substeps: first.substeps + second.substeps,
            factorisations: first.factorisations + second.factorisations,
            gradients: first.gradients + second.gradients,
            load_updates: first.load_updates + second.load_updates,
            krylov_products: first.krylov_products + second.krylov_products,
            seconds: start.elapsed().as_secs_f64(),
            ..second
        };
        self.last_report = total;
        Ok(total)
    }
}
