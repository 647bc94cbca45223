//! The fuzzer's side of the C ABI: the instances it drives with what it
//! expects of them (the FMI 2.0 co-simulation state machine, written from the standard's
//! table of allowed calls, section 4.2.4, not from the FMU's code), and the per-call checks.

use codend::fmi::types::*;
use std::ffi::c_void;

pub use crate::fmi_log::{logger, Log};

pub fn callbacks(log: Option<&Log>) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: log.map(|_| logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log.map_or(std::ptr::null_mut(), |l| l as *const Log as *mut c_void),
    })
}

// ---------------------------------------------------------------------------------------
// The state machine the fuzzer expects.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum M {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

/// The functions that take an instance (FreeInstance has no status and is handled apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    States,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    Status,
}

impl F {
    /// FMI 2.0, table of section 4.2.4 (co-simulation), for the states a synchronous FMU can
    /// be in (never StepInProgress or StepCanceled).
    pub fn allowed(self, m: M) -> bool {
        use M::*;
        match self {
            F::SetDebugLogging | F::Reset | F::States => true,
            F::SetupExperiment | F::EnterInitializationMode => m == Instantiated,
            F::ExitInitializationMode => m == InitializationMode,
            F::Terminate => matches!(m, StepComplete | StepFailed),
            F::Get | F::GetDirectionalDerivative => m != Instantiated,
            F::Set | F::SetRealInputDerivatives => {
                matches!(m, Instantiated | InitializationMode | StepComplete)
            }
            F::GetRealOutputDerivatives => {
                matches!(m, StepComplete | StepFailed | Terminated | Error)
            }
            F::DoStep => m == StepComplete,
            F::CancelStep => false,
            F::Status => matches!(m, StepComplete | StepFailed | Terminated),
        }
    }
}

/// A saved FMU state the fuzzer knows: its handle, the machine state it holds (None when
/// unknown: deserialised from corrupted bytes), and whether it came from intact bytes.
#[derive(Clone, Copy, Debug)]
pub struct Saved {
    pub handle: fmi2FMUstate,
    pub machine: Option<M>,
    pub intact: bool,
}

pub struct Inst {
    pub c: fmi2Component,
    pub log: Box<Log>,
    pub has_logger: bool,
    pub _callbacks: Box<fmi2CallbackFunctions>,
    /// None: unknown (after restoring a state of unknown content).
    pub machine: Option<M>,
    pub states: Vec<Saved>,
    /// Whether Error / Discard messages reach the logger (SetDebugLogging can switch them off).
    pub error_logged: bool,
    pub discard_logged: bool,
    pub all_logged: bool,
    pub id: usize,
}

impl Inst {
    pub fn allowed(&self, f: F) -> Option<bool> {
        self.machine.map(|m| f.allowed(m))
    }

    pub fn state(&self, handle: fmi2FMUstate) -> Option<Saved> {
        self.states.iter().copied().find(|s| s.handle == handle)
    }

    /// fmi2SetDebugLogging(on, categories) succeeded: track what reaches the logger.
    pub fn logging(&mut self, on: bool, categories: &[String]) {
        if categories.is_empty() {
            self.error_logged = on;
            self.discard_logged = on;
            self.all_logged = on;
        }
        for c in categories {
            match c.as_str() {
                "logStatusError" => self.error_logged = on,
                "logStatusDiscard" => self.discard_logged = on,
                "logAll" => self.all_logged = on,
                _ => {}
            }
        }
    }

    fn expects_message(&self, status: fmi2Status) -> bool {
        self.has_logger
            && (self.all_logged
                || match status {
                    fmi2Status::fmi2Error => self.error_logged,
                    fmi2Status::fmi2Discard => self.discard_logged,
                    _ => false,
                })
    }

    /// The checks after every call on this instance. `allowed`: what the state machine says
    /// (None: unknown state). Returns a description of the first broken invariant.
    pub fn check(
        &self,
        f: F,
        name: &str,
        status: fmi2Status,
        allowed: Option<bool>,
    ) -> Result<(), String> {
        let entries = self.log.take();
        check_status(status)?;
        if allowed == Some(false) && status != fmi2Status::fmi2Error {
            return Err(format!(
                "{name} in state {:?} is not allowed but returned {status:?}",
                self.machine
            ));
        }
        for e in &entries {
            if e.format != "%s" {
                return Err(format!("{name} logged with format {:?}", e.format));
            }
            if e.text.contains("internal error") {
                return Err(format!("{name}: a panic was caught: {}", e.text));
            }
        }
        let failed = matches!(status, fmi2Status::fmi2Error | fmi2Status::fmi2Discard);
        // fmi2SetDebugLogging may switch the very category its own failure goes to: skip it.
        if failed && f != F::SetDebugLogging && self.expects_message(status) {
            let category = if status == fmi2Status::fmi2Error {
                "logStatusError"
            } else {
                "logStatusDiscard"
            };
            let said = entries
                .iter()
                .any(|e| e.status == status && e.category == category && e.text.starts_with(name));
            if !said {
                return Err(format!(
                    "{name} returned {status:?} without a {category} message: {entries:?}"
                ));
            }
        }
        Ok(())
    }
}

/// Statuses a synchronous FMU that never gives up may return: fmi2Pending only comes from an
/// asynchronous fmi2DoStep and modelDescription.xml says fmi2Fatal is not used.
pub fn check_status(status: fmi2Status) -> Result<(), String> {
    match status as i32 {
        0..=3 => Ok(()),
        other => Err(format!("status {other} ({status:?})")),
    }
}
