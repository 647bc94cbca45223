//! The cold solve: from the initial guess at the scene's inputs, or — where the guess on the
//! opening is far from the equilibrium and the guess on a circle is not
//! (`NetGeometry::round_start_radius`: a T90 or square net without knot bending on an
//! ellipse, or a flat ellipse or four-knot opening under dead loads) — first the equilibrium
//! on that circle, then one warm step to the opening from the tangent prediction. Measured
//! with `codend solve` (paper law, 1 m/s; direct → this route): 20×10 T90 at 0.4 × 0.3 m
//! 256 → 15 Newton iterations, 0.69 → 0.06 s (Morison drag 496 → 26); 50×13 T90 (knot side
//! 0.02 m) at 0.69 × 0.41 m 329 → 35, 3.6 → 0.51 s (Morison 395 → 99, 7.2 → 2.6 s); 50×52
//! square at 0.29 × 0.17 m 90 → 30, 1.26 → 0.68 s; 20×10 square at 0.3 × 0.25 m 115 → 20.
//! Where the flow is more than one turn step (15°) and at most 100° off the axis, first the
//! equilibrium at the axial flow of the same speed, then warm steps turning the flow (finer
//! beyond 75°; README, *Cold starts at a yawed flow*). Where the flow runs back through the
//! opening (a negative x component) and the scene keeps the mirror in the opening's plane,
//! the cold solve of the mirrored flow, mirrored back (reversed flow is then the axial one).
//! A route that fails hands over to the direct solve from the guess, within the same time
//! budget.

use super::{ColdStart, Inputs, Scene, SceneError, SolveReport};
use crate::solver::Progress;
use nalgebra::Vector3;
use std::time::Instant;

/// Largest turn of the flow per warm step of the route through the axial flow, rad: measured
/// on the 20×10 net of 0.25 m meshes, 0 → 90° yaw under Morison drag fails in one step (and in
/// steps of 30°) but takes 1,153–1,298 iterations in steps of 10°–20° (0.7–0.8 s); under the
/// paper's loads every step size converges.
pub(super) const TURN_STEP: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// Beyond this angle between the flow and the axis the route turns by at most [`FINE_STEP`],
/// rad: the net lies ever closer to the opening's plane, and on the 20×10 net under Morison
/// drag the turn 75° → 90° failed in one step (766 iterations in 9 sub-steps, 9.8e-2 N) but
/// converged in steps of 5° or 2.5° (the whole route 989 and 904 iterations, 1.2 s).
pub(super) const FINE_FROM: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// The largest turn per warm step beyond [`FINE_FROM`], rad.
pub(super) const FINE_STEP: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Largest angle between the flow and the axis for which a cold start goes through the axial
/// flow, rad: beyond it (the flow blowing the net back through its opening) the direct solve
/// from the guess is the one measured to converge (reversed flow).
const TURNED_UP_TO: f64 = 100.0 * std::f64::consts::PI / 180.0;

/// The angle between the flow of `inputs` and the axis (+x) when it is more than one
/// [`TURN_STEP`] and at most [`TURNED_UP_TO`], rad. Up to one turn step the direct solve is as
/// fast or faster (paper net, Morison drag: 5° 0.65 s direct against 0.76 s routed, 10° 1.41
/// against 1.49 s; the paper's loads the same 19 and 23 iterations either way).
fn turned_flow(inputs: &Inputs) -> Option<f64> {
    let speed = inputs.flow.norm();
    if !(speed > 0.0) {
        return None;
    }
    let angle = (inputs.flow.x / speed).clamp(-1.0, 1.0).acos();
    (angle > TURN_STEP && angle <= TURNED_UP_TO).then_some(angle)
}

/// The angles (rad) the route through the axial flow turns the flow to on its way to `angle`:
/// equal turns of at most [`TURN_STEP`] up to [`FINE_FROM`], then of at most [`FINE_STEP`].
fn turn_angles(angle: f64) -> Vec<f64> {
    let coarse_to = angle.min(FINE_FROM);
    let coarse = (coarse_to / TURN_STEP).ceil() as usize;
    let mut angles: Vec<f64> = (1..=coarse)
        .map(|k| coarse_to * k as f64 / coarse as f64)
        .collect();
    if angle > coarse_to {
        let fine = ((angle - coarse_to) / FINE_STEP).ceil() as usize;
        angles.extend((1..=fine).map(|k| coarse_to + (angle - coarse_to) * k as f64 / fine as f64));
    }
    angles
}

impl Scene {
    /// The first equilibrium of the scene's inputs from the guess in `self.state` (the scene
    /// as built); its time and time budget count from `start`.
    pub(super) fn equilibrate_cold(
        &mut self,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        let inputs = self.state.inputs;
        let auto = self.settings.cold_start == ColdStart::Auto;
        if auto && inputs.flow.x < 0.0 {
            if let Some(report) = self.cold_through_the_mirrored_flow(inputs, progress, start)? {
                return Ok(report);
            }
        }
        let dead = !self.loads.follow_the_net(&inputs);
        let circle = self.geometry.round_start_radius(dead).filter(|_| auto);
        let turned = turned_flow(&inputs).filter(|_| auto && circle.is_none());
        if circle.is_some() || turned.is_some() {
            let guess = self.state.clone();
            let routed = match (circle, turned) {
                (Some(radius), _) => self.through_the_circle(inputs, radius, progress, start),
                (None, Some(angle)) => self.through_the_axial_flow(inputs, angle, progress, start),
                (None, None) => unreachable!("one of the two routes was chosen"),
            };
            let error = match routed {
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

    /// A step from the net at rest (no flow: every twine slack, its shape whatever the last
    /// solve left, no better a start than the guess) to a flow: the cold solve at `target`
    /// from its guess, as [`Scene::solve_cold`]. `None` where the scene is not at rest or
    /// that solve did not converge (the state is then as before, for the warm step).
    /// Measured on the stress suite's 20×10 net, 0 → 1 m/s with k1 = 1e5 N: the warm step
    /// stopped at the cap (1,200 iterations in 6 sub-steps, 3.5e-2 N); the circle's guess is
    /// its equilibrium. The predictor's path restarts at `at`, the step's path parameter.
    pub(super) fn step_from_rest(
        &mut self,
        target: Inputs,
        at: f64,
        progress: &mut dyn FnMut(Progress),
    ) -> Option<Result<SolveReport, SceneError>> {
        let at_rest = self.state.inputs.flow == Vector3::zeros() && self.state.converged;
        if !at_rest || target.flow == Vector3::zeros() {
            return None;
        }
        let start = Instant::now();
        let saved = self.state.clone();
        let result = self.guess_at(&target, start).and_then(|()| {
            self.history.clear();
            self.equilibrate_cold(progress, start)
        });
        match result {
            Ok(report) => {
                self.start_path_at(at);
                Some(Ok(report))
            }
            Err(SceneError::NotConverged(_)) => self.return_to(saved).err().map(Err),
            Err(e) => Some(self.return_to(saved).and(Err(e))),
        }
    }

    /// The equilibrium at the axial flow of the same speed from its own guess (the
    /// axisymmetric one, exact on a circle), then warm steps turning the flow through `angle`
    /// (rad, its angle with the axis) to `inputs`'s direction by at most [`TURN_STEP`] each;
    /// the report counts every solve.
    fn through_the_axial_flow(
        &mut self,
        inputs: Inputs,
        angle: f64,
        progress: &mut dyn FnMut(Progress),
        start: Instant,
    ) -> Result<SolveReport, SceneError> {
        let speed = inputs.flow.norm();
        // The unit vector across the axis in the plane of the axis and the flow.
        let direction = inputs.flow / speed;
        let across = (direction - Vector3::x() * direction.x).normalize();
        let axial = Inputs {
            flow: Vector3::new(speed, 0.0, 0.0),
            ..inputs
        };
        self.guess_at(&axial, start)?;
        let mut total = self.equilibrate(axial, 0.0, progress, start)?;
        let angles = turn_angles(angle);
        for (k, &t) in angles.iter().enumerate() {
            let flow = if k + 1 == angles.len() {
                inputs.flow
            } else {
                speed * (Vector3::x() * t.cos() + across * t.sin())
            };
            // From the tangent prediction, corrected by Newton on the residual, as from the
            // circle: under dead loads the minimisation path from the rescaled equilibrium took
            // 7× the time (paper net at 30°: 2,090 iterations, 14 s, against 115, 2.1 s).
            self.tangent_for_any_change = true;
            let report = self.equilibrate(Inputs { flow, ..inputs }, 0.0, progress, start);
            self.tangent_for_any_change = false;
            total = followed_by(&total, report?, start);
        }
        self.last_report = total;
        Ok(total)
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
        let total = followed_by(&first, second?, start);
        self.last_report = total;
        Ok(total)
    }
}

/// The report of two solves in a row: `second`'s, with the counts of both, timed from `start`.
pub(super) fn followed_by(first: &SolveReport, second: SolveReport, start: Instant) -> SolveReport {
    SolveReport {
        iterations: first.iterations + second.iterations,
        substeps: first.substeps + second.substeps,
        factorisations: first.factorisations + second.factorisations,
        gradients: first.gradients + second.gradients,
        load_updates: first.load_updates + second.load_updates,
        krylov_products: first.krylov_products + second.krylov_products,
        chord_steps: first.chord_steps + second.chord_steps,
        seconds: start.elapsed().as_secs_f64(),
        ..second
    }
}
