//! The call boundary every export goes through: the handle check (only live instances are
//! dereferenced), the state machine (one table of allowed states per function, as in the
//! Reference FMUs), and the panic boundary (a panic becomes `fmi2Error` plus a logged message,
//! never an unwind across the C ABI, and never a line on stderr).

use super::instance::Instance;
use super::logger::Category;
use super::types::*;
use std::cell::{Cell, RefCell};
use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};

/// States of the co-simulation state machine (FMI 2.0, section 4.2.4), as bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Machine {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
}

impl Machine {
    pub fn name(self) -> &'static str {
        match self {
            Machine::Instantiated => "Instantiated",
            Machine::InitializationMode => "InitializationMode",
            Machine::StepComplete => "StepComplete",
            Machine::StepInProgress => "StepInProgress",
            Machine::StepFailed => "StepFailed",
            Machine::StepCanceled => "StepCanceled",
            Machine::Terminated => "Terminated",
            Machine::Error => "Error",
        }
    }

    pub fn code(self) -> u32 {
        self as u32
    }

    pub fn from_code(code: u32) -> Option<Machine> {
        use Machine::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]
        .into_iter()
        .find(|m| m.code() == code)
    }
}

/// The FMI functions that take an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    pub fn name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFMUstate => "fmi2GetFMUstate",
            SetFMUstate => "fmi2SetFMUstate",
            FreeFMUstate => "fmi2FreeFMUstate",
            SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            SerializeFMUstate => "fmi2SerializeFMUstate",
            DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// Why a call in a wrong state can never succeed, where that helps the user.
    pub fn hint(self) -> &'static str {
        match self {
            Function::CancelStep => {
                " (fmi2DoStep runs synchronously and never returns fmi2Pending: there is no step \
                 in progress to cancel)"
            }
            Function::DoStep => " (after fmi2Discard, restore a saved FMU state first)",
            _ => "",
        }
    }

    /// The states in which the function may be called: the one table of the call order.
    pub fn allowed(self) -> u32 {
        use Function::*;
        use Machine::*;
        const fn mask(states: &[Machine]) -> u32 {
            let mut m = 0;
            let mut i = 0;
            while i < states.len() {
                m |= states[i] as u32;
                i += 1;
            }
            m
        }
        const ANY: u32 = mask(&[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]);
        // Everything but a step in progress (free, reset and the FMU-state functions).
        const NOT_IN_STEP: u32 = mask(&[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]);
        const GETTERS: u32 = mask(&[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]);
        const SETTERS: u32 = mask(&[Instantiated, InitializationMode, StepComplete]);
        const STATUS: u32 = mask(&[StepComplete, StepInProgress, StepFailed, Terminated]);
        match self {
            SetDebugLogging => ANY,
            FreeInstance | Reset => NOT_IN_STEP,
            SetupExperiment | EnterInitializationMode => mask(&[Instantiated]),
            ExitInitializationMode => mask(&[InitializationMode]),
            Terminate => mask(&[StepComplete, StepFailed]),
            GetReal | GetInteger | GetBoolean | GetString => GETTERS,
            SetReal | SetInteger | SetBoolean | SetString => SETTERS,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => NOT_IN_STEP,
            GetDirectionalDerivative => GETTERS,
            SetRealInputDerivatives => SETTERS,
            GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            DoStep => mask(&[StepComplete]),
            CancelStep => mask(&[StepInProgress]),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS
            }
        }
    }
}

/// Why a call did not succeed: the status to return, the message to log, and whether the
/// instance can no longer go on by itself (then it enters the Error state, from which
/// fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance lead out).
#[derive(Debug)]
pub struct Failure {
    pub status: fmi2Status,
    pub message: String,
    pub enter_error_state: bool,
}

impl Failure {
    /// fmi2Error for a call that changed nothing (bad argument, refused value).
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Status::fmi2Error,
            message: message.into(),
            enter_error_state: false,
        }
    }

    /// fmi2Error for a call that left the instance unable to go on.
    pub fn broken(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Status::fmi2Error,
            message: message.into(),
            enter_error_state: true,
        }
    }

    /// fmi2Discard (a step that could not reach its end; the instance holds the previous
    /// equilibrium).
    pub fn discard(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Status::fmi2Discard,
            message: message.into(),
            enter_error_state: false,
        }
    }
}

pub type Outcome = Result<fmi2Status, Failure>;

// ---------------------------------------------------------------------------------------
// Live handles: an instance pointer is dereferenced only while it is registered, so a
// double fmi2FreeInstance or a call on a freed or foreign pointer returns fmi2Error instead
// of touching memory.

static LIVE: Mutex<Option<HashSet<usize>>> = Mutex::new(None);

fn live() -> std::sync::MutexGuard<'static, Option<HashSet<usize>>> {
    // A panic while the lock is held cannot happen (only set operations run under it), but a
    // poisoned lock must not make every later call fail.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Turns a new instance into a handle and registers it.
pub fn register(instance: Box<Instance>) -> fmi2Component {
    let ptr = Box::into_raw(instance);
    live().get_or_insert_with(HashSet::new).insert(ptr as usize);
    ptr.cast()
}

/// Unregisters a handle and gives the instance back, if it was live.
pub fn unregister(c: fmi2Component) -> Option<Box<Instance>> {
    let removed = live().as_mut().is_some_and(|set| set.remove(&(c as usize)));
    // SAFETY: the pointer came from Box::into_raw in `register` and was live until now.
    removed.then(|| unsafe { Box::from_raw(c.cast::<Instance>()) })
}

fn is_live(c: fmi2Component) -> bool {
    !c.is_null()
        && live()
            .as_ref()
            .is_some_and(|set| set.contains(&(c as usize)))
}

// ---------------------------------------------------------------------------------------
// Panics: the default hook prints to stderr; inside a boundary a quiet hook keeps the message
// for the logger instead. Outside a boundary the previous hook runs unchanged.

thread_local! {
    static DEPTH: Cell<usize> = const { Cell::new(0) };
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.with(|d| d.get()) > 0 {
                let payload = info.payload();
                let text = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".to_string());
                let at = info
                    .location()
                    .map(|l| format!(" at {}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{text}{at}")));
            } else {
                previous(info)
            }
        }));
    });
}

/// Runs `f` with panics caught and kept quiet; the error is the panic message.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_quiet_hook();
    DEPTH.with(|d| d.set(d.get() + 1));
    let result = catch_unwind(AssertUnwindSafe(f));
    DEPTH.with(|d| d.set(d.get() - 1));
    result.map_err(|_| {
        LAST_PANIC
            .with(|p| p.borrow_mut().take())
            .unwrap_or_else(|| "(no message)".to_string())
    })
}

/// The boundary of every function that takes an instance: handle check, state check, panic
/// boundary, and logging of the failure. `body` runs only on a live instance in an allowed
/// state.
pub fn call(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance) -> Outcome,
) -> fmi2Status {
    if !is_live(c) {
        // No instance, so no logger to tell: the status is all the master gets.
        return fmi2Status::fmi2Error;
    }
    // SAFETY: live handles point to instances made by `register`; FMI forbids concurrent
    // calls on one instance, so this is the only reference.
    let instance = unsafe { &mut *c.cast::<Instance>() };
    let state = instance.machine();
    if state.code() & function.allowed() == 0 {
        instance.logger().log(
            Category::StatusError,
            fmi2Status::fmi2Error,
            &format!(
                "{}: illegal call sequence: not allowed in state {}{}",
                function.name(),
                state.name(),
                function.hint()
            ),
        );
        return fmi2Status::fmi2Error;
    }
    match catch(|| body(&mut *instance)) {
        Ok(Ok(status)) => status,
        Ok(Err(failure)) => {
            if failure.enter_error_state {
                instance.set_machine(Machine::Error);
            }
            instance.logger().log(
                Category::of_status(failure.status),
                failure.status,
                &format!("{}: {}", function.name(), failure.message),
            );
            failure.status
        }
        Err(panic) => {
            instance.set_machine(Machine::Error);
            instance.logger().log(
                Category::StatusError,
                fmi2Status::fmi2Error,
                &format!(
                    "{}: internal error (a bug; please report it): {panic}. The instance is \
                     in the Error state: restore a saved FMU state, reset or free it.",
                    function.name()
                ),
            );
            fmi2Status::fmi2Error
        }
    }
}

/// fmi2FreeInstance: frees a live instance (and its FMU states); an unknown or already freed
/// handle is ignored.
pub fn free(c: fmi2Component) {
    if !is_live(c) {
        return;
    }
    // SAFETY: live handle, see `call`.
    let instance = unsafe { &*c.cast::<Instance>() };
    if instance.machine().code() & Function::FreeInstance.allowed() == 0 {
        instance.logger().log(
            Category::StatusError,
            fmi2Status::fmi2Error,
            "fmi2FreeInstance: illegal call sequence: a step is in progress",
        );
        return;
    }
    let _ = catch(|| drop(unregister(c)));
}
