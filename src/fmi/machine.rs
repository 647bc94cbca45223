//! The vocabulary of the FMI 2.0 co-simulation state machine (section 4.2.4): its states as
//! bits, and the one table of the states in which each exported function may be called (as in
//! the Reference FMUs). The dispatch that applies the table is `boundary.rs`.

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
    /// Every state, once.
    pub const ALL: [Machine; 8] = [
        Machine::Instantiated,
        Machine::InitializationMode,
        Machine::StepComplete,
        Machine::StepInProgress,
        Machine::StepFailed,
        Machine::StepCanceled,
        Machine::Terminated,
        Machine::Error,
    ];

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
        Machine::ALL.into_iter().find(|m| m.code() == code)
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
        const ANY: u32 = mask(&Machine::ALL);
        // Everything but a step in progress (free, reset and the FMU-state functions).
        const NOT_IN_STEP: u32 = ANY & !(StepInProgress as u32);
        // Once initialisation has begun, outside a step.
        const GETTERS: u32 = NOT_IN_STEP & !(Instantiated as u32);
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
