//! The cold solve: from the initial guess at the scene's inputs, or — where the guess on the
//! opening is far from the equilibrium and the guess on a circle is not
//! (`NetGeometry::round_start_radius`: a T90 or square net without knot bending on an
//! ellipse) — first the equilibrium on that circle, then one warm step to the opening from the
//! tangent prediction. Measured with `codend solve` (paper law, 1 m/s; direct → this route):
//! 20×10 T90 at 0.4 × 0.3 m 256 → 15 Newton iterations, 0.69 → 0.06 s (Morison drag 496 → 26);
//! 50×13 T90 (knot side 0.02 m) at 0.69 × 0.41 m 329 → 35, 3.6 → 0.51 s (Morison 395 → 99,
//! 7.2 → 2.6 s); 50×52 square at 0.29 × 0.17 m 90 → 30, 1.26 → 0.68 s; 20×10 square at
//! 0.3 × 0.25 m 115 → 20. A route that fails hands over to the direct solve from the guess,
//! within the same time budget.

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
            let error = match self.through_the_circle(inputs, radius, progress, start) {
                Ok(report) => return Ok(report),
                Err(e) => e,
            };
            // Back to the guess on the opening: for the direct solve, or as the error leaves it.
            self.return_to(guess)?;
            self.history.clear();
            if !matches!(error, SceneError::NotConverged(_)) {
                return Err(error);
            }
        }
        self.equilibrate(inputs, 0.0, progress, start)
    }

    /// Puts the opening at the size of `inputs` and the initial guess there (not an
    /// equilibrium) in `self.state`; the guess's time budget counts from `start`.
    pub(super) fn guess_at(&mut self, inputs: &Inputs, start: Instant) -> Result<(), SceneError> {
        self.geometry
            .set_opening_size(inputs.opening_a, inputs.opening_b)?;
        let catch = self.loads.catch_at(&self.geometry, inputs)?;
        self.state.positions = self.geometry.initial_positions(
            self.energy.law(),
            &self.loads.model,
            catch.as_ref().map(|(r, p)| (r, *p)),
            inputs.flow,
            super::budget::deadline(&self.settings, start),
        );
        self.state.inputs = *inputs;
        self.state.converged = false;
        Ok(())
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
        self.guess_at(&circle, start)?;
        let first = self.equilibrate(circle, 0.0, progress, start)?;
        // From the tangent prediction, corrected by Newton on the residual, whatever the size
        // of the change: from the same prediction the minimisation path crawled (50×13 T90:
        // 193 iterations against 35; 50×52 square: 303 against 30), its line minimisation
        // along directions that the slack twines' regularisation makes far too long or short.
        self.tangent_for_any_change = true;
        let second = self.equilibrate(inputs, 0.0, progress, start);
        self.tangent_for_any_change = false;
        let second = second?;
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
