//! The 34 functions of FMI 2.0 (common and co-simulation), exported unprefixed from the
//! shared library. Each is a one-line delegation through [`call`] (handle, state machine,
//! panic boundary, failure logging) to [`Instance`]; arguments are turned into safe
//! references by [`ptr`] inside the boundary. No panic crosses the C ABI: [`call`] and
//! [`catch`] run the body under `std::panic::catch_unwind` (in `boundary.rs`) and turn a panic
//! into fmi2Error plus a logged message.
//!
//! # Safety
//! The master must pass what `fmi2FunctionTypes.h` describes: valid pointers with the given
//! lengths (NULL is accepted, and refused with fmi2Error, where an array is empty or a pointer
//! is missing) and an `fmi2Component` from `fmi2Instantiate` (an unknown or freed one is refused
//! without being dereferenced).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::boundary::{self, call, catch};
use super::failure::Failure;
use super::instance::Instance;
use super::logger::{log_without_instance, Logger};
use super::machine::Function as F;
use super::ptr;
use super::resources;
use super::types::*;
use super::value::{Boolean, Integer, Real};
use super::variables::GUID;
use std::ffi::{c_char, CStr};

// ---------------------------------------------------------------------------------------
// Inquire version numbers and set the debug logging

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, F::SetDebugLogging, |i| {
        let names = unsafe { ptr::slice(categories, nCategories, "categories[]")? };
        let names = names
            .iter()
            .enumerate()
            .map(|(k, &p)| unsafe { ptr::utf8(p, &format!("categories[{k}]")) }.map(String::from))
            .collect::<Result<Vec<_>, _>>()?;
        i.set_debug_logging(loggingOn != fmi2False, &names)
    })
}

// ---------------------------------------------------------------------------------------
// Creation and destruction of instances

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = visible; // no user interface
    catch(|| unsafe {
        instantiate(
            instanceName,
            fmuType,
            fmuGUID,
            fmuResourceLocation,
            functions,
            loggingOn,
        )
    })
    .unwrap_or(std::ptr::null_mut())
}

unsafe fn instantiate(
    name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null()
        || (functions as usize) % std::mem::align_of::<fmi2CallbackFunctions>() != 0
    {
        return std::ptr::null_mut(); // no logger to tell
    }
    // SAFETY: non-NULL and aligned; the master passes its callback table.
    let callbacks = unsafe { *functions };
    let fail = |name: &CStr, message: &str| {
        log_without_instance(
            callbacks.logger,
            callbacks.componentEnvironment,
            name,
            &format!("fmi2Instantiate: {message}"),
        );
        std::ptr::null_mut()
    };
    if name.is_null() {
        return fail(c"(NULL)", "instanceName is NULL");
    }
    // SAFETY: non-NULL C string from the master.
    let name = unsafe { CStr::from_ptr(name) };
    if name.to_bytes().iter().all(u8::is_ascii_whitespace) {
        return fail(name, "instanceName is empty");
    }
    if fmu_type != fmi2CoSimulation {
        return fail(
            name,
            &format!("fmuType = {fmu_type}; this FMU supports Co-Simulation (1) only"),
        );
    }
    if guid.is_null() {
        return fail(name, "fmuGUID is NULL");
    }
    // SAFETY: non-NULL C string from the master.
    let given = unsafe { CStr::from_ptr(guid) }.to_string_lossy();
    if given != GUID {
        return fail(
            name,
            &format!(
                "fmuGUID = {given:?} does not match this binary's {GUID:?}: the \
                 modelDescription.xml and the shared library come from different builds"
            ),
        );
    }
    let logger = Logger::new(
        callbacks.logger,
        callbacks.componentEnvironment,
        name,
        logging_on != fmi2False,
    );
    let resources = if location.is_null() {
        Err("fmi2Instantiate got no fmuResourceLocation (NULL)".to_string())
    } else {
        // SAFETY: non-NULL C string from the master.
        match unsafe { CStr::from_ptr(location) }.to_str() {
            Ok(s) => resources::directory(s),
            Err(_) => Err("fmuResourceLocation is not UTF-8".to_string()),
        }
    };
    boundary::register(Box::new(Instance::new(logger, resources)))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    boundary::free(c);
}

// ---------------------------------------------------------------------------------------
// Enter and exit initialisation mode, terminate and reset

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    // The tolerance is relative (for integrators); the equilibrium's is solver.tolerance, N.
    let _ = (toleranceDefined, tolerance);
    let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
    call(c, F::SetupExperiment, |i| {
        i.setup_experiment(startTime, stop)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        F::EnterInitializationMode,
        Instance::enter_initialization_mode,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        F::ExitInitializationMode,
        Instance::exit_initialization_mode,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, F::Terminate, Instance::terminate)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, F::Reset, Instance::reset)
}

// ---------------------------------------------------------------------------------------
// Getting and setting variable values

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, F::GetReal, |i| unsafe {
        i.get::<Real>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice_mut(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    call(c, F::GetInteger, |i| unsafe {
        i.get::<Integer>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice_mut(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, F::GetBoolean, |i| unsafe {
        i.get::<Boolean>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice_mut(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, F::GetString, |i| unsafe {
        i.get_string(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice_mut(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    call(c, F::SetReal, |i| unsafe {
        i.set::<Real>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    call(c, F::SetInteger, |i| unsafe {
        i.set::<Integer>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    call(c, F::SetBoolean, |i| unsafe {
        i.set::<Boolean>(
            ptr::slice(vr, nvr, "vr[]")?,
            ptr::slice(value, nvr, "value[]")?,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, F::SetString, |i| unsafe {
        let vrs = ptr::slice(vr, nvr, "vr[]")?;
        let mut strings = Vec::with_capacity(nvr);
        for (k, &p) in ptr::slice(value, nvr, "value[]")?.iter().enumerate() {
            strings.push(ptr::c_str(p, &format!("value[{k}]"))?);
        }
        i.set_strings(vrs, &strings)
    })
}

// ---------------------------------------------------------------------------------------
// Getting and setting the complete FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, F::GetFMUstate, |i| {
        i.get_fmu_state(unsafe { ptr::out(FMUstate, "FMUstate")? })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call(c, F::SetFMUstate, |i| i.set_fmu_state(FMUstate))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, F::FreeFMUstate, |i| {
        i.free_fmu_state(unsafe { ptr::out(FMUstate, "FMUstate")? })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call(c, F::SerializedFMUstateSize, |i| {
        let size = unsafe { ptr::out(size, "size")? };
        *size = i.serialized_size(FMUstate)?;
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call(c, F::SerializeFMUstate, |i| {
        i.serialize(FMUstate, unsafe {
            ptr::slice_mut(serializedState, size, "serializedState[]")?
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, F::DeSerializeFMUstate, |i| unsafe {
        let bytes = ptr::slice(serializedState.cast::<u8>(), size, "serializedState[]")?;
        i.deserialize(bytes, ptr::out(FMUstate, "FMUstate")?)
    })
}

// ---------------------------------------------------------------------------------------
// Partial derivatives: not provided

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    call(c, F::GetDirectionalDerivative, |i| unsafe {
        i.directional_derivative(
            ptr::slice(vUnknown_ref, nUnknown, "vUnknown_ref[]")?,
            ptr::slice(vKnown_ref, nKnown, "vKnown_ref[]")?,
            ptr::slice(dvKnown, nKnown, "dvKnown[]")?,
            ptr::slice_mut(dvUnknown, nUnknown, "dvUnknown[]")?,
        )
    })
}

// ---------------------------------------------------------------------------------------
// Co-simulation

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    call(c, F::SetRealInputDerivatives, |_| {
        Err(Failure::error(
            "not supported: the FMU cannot interpolate inputs (canInterpolateInputs=\"false\"); \
             each step solves at the inputs set before it",
        ))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    call(c, F::GetRealOutputDerivatives, |_| {
        Err(Failure::error(
            "not supported: the FMU provides no output derivatives \
             (maxOutputDerivativeOrder=\"0\")",
        ))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    // States are cheap copies kept until freed; the promise changes nothing here.
    let _ = noSetFMUStatePriorToCurrentPoint;
    call(c, F::DoStep, |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // Only allowed while a step is in progress, which never happens (steps are synchronous):
    // the boundary refuses the call with a message.
    call(c, F::CancelStep, |_| Ok(fmi2Status::fmi2OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let _ = value;
    call(c, F::GetStatus, |i| {
        Err(i.unavailable_status(s, "fmi2Status"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, F::GetRealStatus, |i| {
        let value = unsafe { ptr::out(value, "value")? };
        *value = i.real_status(s)?;
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let _ = value;
    call(c, F::GetIntegerStatus, |i| {
        Err(i.unavailable_status(s, "Integer"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, F::GetBooleanStatus, |i| {
        let value = unsafe { ptr::out(value, "value")? };
        *value = if i.boolean_status(s)? {
            fmi2True
        } else {
            fmi2False
        };
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let _ = value;
    call(c, F::GetStringStatus, |i| {
        Err(i.unavailable_status(s, "String"))
    })
}
