//! One FMU instance: the parameter and input values, the scene (built at
//! `fmi2ExitInitializationMode`, or earlier when an output is read in initialisation mode), the
//! communication time, the last step's report and the saved FMU states.
//!
//! Failure policy (what the master sees):
//! - a call that changes nothing — wrong order, NULL pointer, unknown value reference, a value
//!   refused by a setter (NaN, infinite, out of bounds, non-positive size) — returns `fmi2Error`
//!   with a message and leaves the instance exactly as it was (a refused value is not stored);
//! - a step that reaches no equilibrium (no convergence within the iteration cap and the
//!   continuation depth, an opening the net cannot reach) returns `fmi2Discard` with a message;
//!   the instance keeps the previous equilibrium and enters StepFailed, from which the master
//!   restores a state saved before the step (`fmi2SetFMUstate`) and goes on;
//! - a failure to build the net or its first equilibrium at `fmi2ExitInitializationMode`
//!   returns `fmi2Error` and enters the Error state (fix the parameters after `fmi2Reset`).

// The fmi2StatusKind constants keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

mod access;
mod derivatives;
mod outputs;
mod parameters;
mod profile;
mod snapshots;

use super::failure::{Failure, Outcome};
use super::logger::{Category, Logger};
use super::machine::Machine;
use super::snapshot::{SavedScene, Snapshot, StepReport};
use super::types::*;
use super::value::{check_value, Value};
use super::variables::*;
use crate::scene::{
    CatchSettings, CodendSpec, Inputs, LoadModel, MeshType, Method, NetSource, Opening, Progress,
    Scene, SceneConfig, SceneError, SolverSettings, TwineLaw,
};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The scene and what it was built with.
struct Built {
    scene: Scene,
    /// Opening size at construction, m (a net file's fixed knots are scaled relative to it).
    opening: (f64, f64),
}

/// One instance.
pub struct Instance {
    logger: Logger,
    /// The resources folder, or why there is none.
    resources: Result<PathBuf, String>,
    machine: Machine,
    /// Communication time of the current equilibrium, s.
    time: f64,
    start_time: f64,
    /// Parameter and input values, indexed like [`VARIABLES`].
    values: Vec<Value>,
    built: Option<Built>,
    report: StepReport,
    /// FMU states handed out by fmi2GetFMUstate, by address. Owned here so that freeing the
    /// instance frees them and an unknown pointer is refused, not dereferenced.
    snapshots: BTreeMap<usize, Box<Snapshot>>,
}

impl Instance {
    pub fn new(logger: Logger, resources: Result<PathBuf, String>) -> Self {
        Instance {
            logger,
            resources,
            machine: Machine::Instantiated,
            time: 0.0,
            start_time: 0.0,
            values: VARIABLES.iter().map(Value::start).collect(),
            built: None,
            report: StepReport::default(),
            snapshots: BTreeMap::new(),
        }
    }

    pub fn machine(&self) -> Machine {
        self.machine
    }

    pub fn set_machine(&mut self, machine: Machine) {
        self.machine = machine;
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    // -----------------------------------------------------------------------------------
    // Life cycle

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Outcome {
        self.logger
            .set_debug_logging(on, categories)
            .map_err(Failure::error)?;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Outcome {
        if !start_time.is_finite() {
            return Err(Failure::error(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time {
            if stop.is_nan() || stop < start_time {
                return Err(Failure::error(format!(
                    "stopTime = {stop} is before startTime = {start_time}"
                )));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.machine = Machine::InitializationMode;
        Ok(fmi2Status::fmi2OK)
    }

    /// Computes the first equilibrium (if an output read has not done so already) at the
    /// current inputs.
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.ensure_equilibrium().map_err(Failure::broken)?;
        self.time = self.start_time;
        self.machine = Machine::StepComplete;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.machine = Machine::Terminated;
        Ok(fmi2Status::fmi2OK)
    }

    /// Back to the state after fmi2Instantiate: start values, no scene, time 0. Saved FMU
    /// states stay valid (they carry their own parameters).
    pub fn reset(&mut self) -> Outcome {
        self.values = VARIABLES.iter().map(Value::start).collect();
        self.built = None;
        self.report = StepReport::default();
        self.time = 0.0;
        self.start_time = 0.0;
        self.machine = Machine::Instantiated;
        Ok(fmi2Status::fmi2OK)
    }

    /// Makes the scene hold the equilibrium of the current parameters and inputs: builds it
    /// (cold) if needed, else moves it (warm).
    fn ensure_equilibrium(&mut self) -> Result<(), String> {
        let inputs = self.inputs();
        if self.built.is_none() {
            let opening = (inputs.opening_a, inputs.opening_b);
            let (config, base) = self.scene_config(opening, inputs.flow, inputs.blocked_meshes)?;
            let logger = &self.logger;
            let scene = if logger.enabled(Category::NonlinearSystems) {
                Scene::new_with(&config, base.as_deref(), &mut |p| log_progress(logger, p))
            } else {
                Scene::new(&config, base.as_deref())
            }
            .map_err(|e| format!("no first equilibrium: {e}"))?;
            let mut scene = scene;
            scene.start_path_at(self.time);
            self.report = StepReport::from(scene.last_report());
            self.log_solve("first equilibrium (cold start)");
            self.built = Some(Built { scene, opening });
            return Ok(());
        }
        self.solve(inputs, self.time)
            .map_err(|e| format!("no equilibrium at the initial inputs: {e}"))
    }

    /// Moves the scene to `inputs` at communication time `at` (s; the predictor extrapolates
    /// in it); on failure the scene is unchanged and the report says the step did not converge.
    fn solve(&mut self, inputs: Inputs, at: f64) -> Result<(), SceneError> {
        let built = self.built.as_mut().expect("called with a scene");
        let logger = &self.logger;
        let result = if logger.enabled(Category::NonlinearSystems) {
            built
                .scene
                .update_at(inputs, at, &mut |p| log_progress(logger, p))
        } else {
            built.scene.update_at(inputs, at, &mut |_| {})
        };
        match result {
            Ok(report) => {
                self.report = StepReport::from(report);
                if report.iterations > 0 {
                    self.log_solve("equilibrium (warm start)");
                }
                Ok(())
            }
            Err(e) => {
                self.report = match &e {
                    SceneError::NotConverged(r) => StepReport::from(*r),
                    _ => StepReport::default(),
                };
                self.report.converged = false;
                if matches!(&e, SceneError::NotConverged(r) if r.factorisation_failed()) {
                    self.logger.log(
                        Category::SingularLinearSystems,
                        fmi2Status::fmi2OK,
                        &format!("the Hessian could not be factorised: {e}"),
                    );
                }
                Err(e)
            }
        }
    }

    fn log_solve(&self, what: &str) {
        if self.logger.enabled(Category::NonlinearSystems) {
            let r = &self.report;
            let residual = self
                .built
                .as_ref()
                .map_or(f64::NAN, |b| b.scene.outputs().residual);
            self.logger.log(
                Category::NonlinearSystems,
                fmi2Status::fmi2OK,
                &format!(
                    "{what}: {} iterations in {} sub-steps, residual {residual:.3e} N, {:.3} ms",
                    r.iterations,
                    r.substeps,
                    r.seconds * 1e3
                ),
            );
        }
    }

    // -----------------------------------------------------------------------------------
    // Co-simulation

    /// One communication step: the equilibrium of the current inputs, warm-started from the
    /// previous one (no solve at all when the inputs have not changed).
    pub fn do_step(&mut self, current: f64, step: f64) -> Outcome {
        if !(step.is_finite() && step > 0.0) {
            return Err(Failure::error(format!(
                "communicationStepSize = {step}; it must be finite and > 0"
            )));
        }
        // Masters add step sizes in their own order: allow rounding, catch real gaps.
        let tolerance = 1e-9 * self.time.abs().max(1.0);
        if !current.is_finite() || (current - self.time).abs() > tolerance {
            return Err(Failure::error(format!(
                "currentCommunicationPoint = {current} s does not continue from the last \
                 communication point {} s",
                self.time
            )));
        }
        if !(current + step).is_finite() {
            return Err(Failure::error(format!(
                "the step from t = {current} s by {step} s ends at an infinite time"
            )));
        }
        let inputs = self.inputs();
        match self.solve(inputs, current + step) {
            Ok(()) => {
                self.time = current + step;
                Ok(fmi2Status::fmi2OK)
            }
            Err(e) => {
                self.machine = Machine::StepFailed;
                Err(Failure::discard(format!(
                    "step from t = {current} s to {} s: {e}. The FMU keeps the equilibrium of \
                     t = {} s; restore an FMU state saved before the step (fmi2SetFMUstate) to \
                     go on",
                    current + step,
                    self.time
                )))
            }
        }
    }

    pub fn real_status(&self, kind: fmi2StatusKind) -> Result<f64, Failure> {
        match kind {
            fmi2LastSuccessfulTime => Ok(self.time),
            _ => Err(self.unavailable_status(kind, "Real")),
        }
    }

    pub fn boolean_status(&self, kind: fmi2StatusKind) -> Result<bool, Failure> {
        match kind {
            // The FMU never asks the master to stop: after a failed step it can go on from a
            // restored state.
            fmi2Terminated => Ok(false),
            _ => Err(self.unavailable_status(kind, "Boolean")),
        }
    }
}

impl Instance {
    /// The answer to a status query the FMU has no value for (fmi2Discard, as the standard
    /// says), or fmi2Error for a kind that does not exist.
    pub fn unavailable_status(&self, kind: fmi2StatusKind, type_name: &str) -> Failure {
        status_unavailable(kind, type_name)
    }
}

fn status_unavailable(kind: fmi2StatusKind, type_name: &str) -> Failure {
    let what = match kind {
        fmi2DoStepStatus => {
            "fmi2DoStepStatus: fmi2DoStep runs synchronously and never returns fmi2Pending"
        }
        fmi2PendingStatus => "fmi2PendingStatus: fmi2DoStep never returns fmi2Pending",
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime is a Real status",
        fmi2Terminated => "fmi2Terminated is a Boolean status",
        _ => return Failure::error(format!("{kind} is not an fmi2StatusKind")),
    };
    Failure::discard(format!("no {type_name} status for {what}"))
}

fn log_progress(logger: &Logger, p: Progress) {
    logger.log(
        Category::NonlinearSystems,
        fmi2Status::fmi2OK,
        &format!(
            "iteration {}: energy {:.12e} J, largest nodal residual {:.3e} N, step {:.3e}",
            p.iteration, p.value, p.residual, p.step
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computed_values_have_the_types_of_the_table() {
        let config = SceneConfig {
            net: NetSource::Codend(CodendSpec {
                meshes_around: 20,
                meshes_along: 3,
                mesh_side: 0.25,
            }),
            ..SceneConfig::default()
        };
        let mut instance = Instance::new(
            Logger::new(None, std::ptr::null_mut(), c"test", false),
            Err("none".into()),
        );
        instance.built = Some(Built {
            scene: Scene::unsolved(&config, None).unwrap(),
            opening: (0.8, 0.8),
        });
        for v in &VARIABLES {
            let value = instance.read(v);
            assert_eq!(value.kind(), Some(v.kind), "{}", v.name);
        }
    }
}
