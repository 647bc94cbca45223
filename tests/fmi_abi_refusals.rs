//! The exported FMI 2.0 functions called in-process with what a master must not pass: NULL
//! pointers (and the empty arrays that may be NULL), calls in the wrong order, unknown value
//! references and wrong types, a wrong GUID or Model Exchange, bad values, a net too large for
//! the memory limit, freed instances, and the functions the FMU does not support: each
//! refused without crashing, with a message.
//!
//! Nets: as in `tests/fmi_abi.rs`, 20 meshes around, 10 along, 0.25 m meshes (401 knots).

use codend::fmi::types::*;
use codend::fmi::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmi2Status::*;

mod fmi_log;
mod fmi_master;
use fmi_log::Log;
use fmi_master::{callbacks, vr, Fmu};

#[test]
fn null_pointers_are_refused_without_crashing() {
    unsafe {
        // No component at all.
        let mut x = 0.0;
        let mut i = 0;
        let mut s: fmi2FMUstate = null_mut();
        let mut size = 0usize;
        let c = null_mut();
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 0, null()), fmi2Error);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2Error);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Error);
        assert_eq!(fmi2Terminate(c), fmi2Error);
        assert_eq!(fmi2Reset(c), fmi2Error);
        assert_eq!(fmi2GetReal(c, &200, 1, &mut x), fmi2Error);
        assert_eq!(fmi2GetInteger(c, &1, 1, &mut i), fmi2Error);
        assert_eq!(fmi2SetReal(c, &100, 1, &1.0), fmi2Error);
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2Error);
        assert_eq!(fmi2SetFMUstate(c, s), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2Error);
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), fmi2Error);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), fmi2Error);
        assert_eq!(fmi2CancelStep(c), fmi2Error);
        assert_eq!(
            fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut x),
            fmi2Error
        );
        fmi2FreeInstance(c);

        // NULL arguments of fmi2Instantiate.
        let log = Log::default();
        let cb = callbacks(&log);
        let guid = CString::new(GUID).unwrap();
        assert!(fmi2Instantiate(c"x".as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0).is_null());
        assert!(fmi2Instantiate(null(), 1, guid.as_ptr(), null(), &*cb, 0, 0).is_null());
        assert!(log.contains("instanceName is NULL"));
        assert!(fmi2Instantiate(c" ".as_ptr(), 1, guid.as_ptr(), null(), &*cb, 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), 1, null(), null(), &*cb, 0, 0).is_null());
        assert!(log.contains("fmuGUID is NULL"));
        // A NULL logger is tolerated (nothing is logged), and so is a NULL resource location.
        let silent = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let c = fmi2Instantiate(c"x".as_ptr(), 1, guid.as_ptr(), null(), &silent, 0, 1);
        assert!(!c.is_null());
        assert_eq!(fmi2GetReal(c, &9999, 1, &mut x), fmi2Error);
        fmi2FreeInstance(c);
    }

    // NULL arrays and outputs on a live instance.
    let f = Fmu::small();
    unsafe {
        let mut x = 0.0;
        assert_eq!(fmi2GetReal(f.c, null(), 1, &mut x), fmi2Error);
        assert!(f.log.contains("vr[] is NULL"));
        assert_eq!(fmi2GetReal(f.c, &vr("codend.x"), 1, null_mut()), fmi2Error);
        assert!(f.log.contains("value[] is NULL"));
        assert_eq!(fmi2SetReal(f.c, &vr("flow.x"), 1, null()), fmi2Error);
        assert_eq!(fmi2SetReal(f.c, null(), 1, &1.0), fmi2Error);
        assert_eq!(fmi2GetInteger(f.c, null(), 2, null_mut()), fmi2Error);
        assert_eq!(fmi2GetBoolean(f.c, null(), 1, null_mut()), fmi2Error);
        assert_eq!(fmi2GetString(f.c, null(), 1, null_mut()), fmi2Error);
        let nul: fmi2String = null();
        assert_eq!(fmi2SetString(f.c, &vr("net.file"), 1, &nul), fmi2Error);
        assert_eq!(fmi2GetFMUstate(f.c, null_mut()), fmi2Error);
        assert_eq!(fmi2SetFMUstate(f.c, null_mut()), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(f.c, null_mut()), fmi2Error);
        assert_eq!(
            fmi2SerializedFMUstateSize(f.c, null_mut(), null_mut()),
            fmi2Error
        );
        assert_eq!(
            fmi2SerializeFMUstate(f.c, null_mut(), null_mut(), 10),
            fmi2Error
        );
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(f.c, null(), 10, &mut s), fmi2Error);
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, null_mut()),
            fmi2Error
        );
        assert_eq!(
            fmi2GetBooleanStatus(f.c, fmi2Terminated, null_mut()),
            fmi2Error
        );
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2True, 1, null()), fmi2Error);
        let no_name: fmi2String = null();
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2True, 1, &no_name), fmi2Error);
    }
    // The instance is still fine.
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
}

#[test]
fn empty_arrays_may_be_null() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(fmi2SetReal(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetInteger(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetBoolean(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetString(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2False, 0, null()), fmi2OK);
    }
    f.small_net();
    f.init();
    unsafe {
        assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2GetInteger(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2GetBoolean(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2GetString(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetReal(f.c, null(), 0, null()), fmi2OK);
    }
}

#[test]
fn wrong_call_order_is_an_error_with_a_message() {
    let f = Fmu::new();
    unsafe {
        let mut x = 0.0;
        assert_eq!(fmi2DoStep(f.c, 0.0, 1.0, 0), fmi2Error);
        assert!(
            f.log.contains("fmi2DoStep: illegal call sequence"),
            "{:?}",
            f.log.entries()
        );
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2Terminate(f.c), fmi2Error);
        assert_eq!(fmi2GetReal(f.c, &vr("codend.x"), 1, &mut x), fmi2Error);
        assert!(f.log.last().contains("not allowed in state Instantiated"));
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut x),
            fmi2Error
        );
    }
    f.small_net();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2CancelStep(f.c), fmi2Error);
        assert!(f.log.last().contains("never returns fmi2Pending"));
    }
    // Fixed parameters cannot change after initialisation; the value is kept.
    assert_eq!(f.set_int(&[("net.meshesAround", 30)]), fmi2Error);
    assert!(f
        .log
        .last()
        .contains("net.meshesAround is a fixed parameter"));
    assert_eq!(f.int("net.meshesAround"), 20);
    // Outputs and calculated parameters cannot be set at all.
    assert_eq!(f.set_real(&[("codend.x", 1.0)]), fmi2Error);
    assert!(f.log.last().contains("codend.x is an output"));
    assert_eq!(f.set_int(&[("net.nodes", 1)]), fmi2Error);
    unsafe {
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 0.0, 1.0, 0), fmi2Error);
        assert_eq!(fmi2Terminate(f.c), fmi2Error);
    }
    assert_eq!(f.set_real(&[("flow.x", 2.0)]), fmi2Error);
    // Reset leads out of Terminated.
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    f.enter();
    assert_eq!(
        f.int("net.meshesAround"),
        100,
        "reset restores the start values"
    );
}

#[test]
fn unknown_value_references_and_wrong_types() {
    let f = Fmu::small();
    unsafe {
        let mut x = [7.0, 7.0];
        let refs = [vr("codend.x"), 9999];
        assert_eq!(
            fmi2GetReal(f.c, refs.as_ptr(), 2, x.as_mut_ptr()),
            fmi2Error
        );
        assert!(f.log.last().contains("unknown value reference 9999"));
        assert_eq!(x, [7.0, 7.0], "nothing is written on error");
        assert_eq!(fmi2SetReal(f.c, &9999, 1, &1.0), fmi2Error);
        let mut i = 0;
        assert_eq!(fmi2GetInteger(f.c, &vr("codend.x"), 1, &mut i), fmi2Error);
        assert!(f.log.last().contains("codend.x of type Real, not Integer"));
        assert_eq!(
            fmi2GetReal(f.c, &vr("net.meshesAround"), 1, &mut x[0]),
            fmi2Error
        );
        assert_eq!(fmi2SetInteger(f.c, &vr("flow.x"), 1, &1), fmi2Error);
        let mut b = 0;
        assert_eq!(
            fmi2GetBoolean(f.c, &vr("solver.iterations"), 1, &mut b),
            fmi2Error
        );
        let mut st: fmi2String = null();
        assert_eq!(fmi2GetString(f.c, &vr("flow.x"), 1, &mut st), fmi2Error);
        // Unknown status kinds.
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(f.c, 77, &mut t), fmi2Error);
        assert_eq!(fmi2GetRealStatus(f.c, fmi2Terminated, &mut t), fmi2Discard);
        let mut status = fmi2OK;
        assert_eq!(
            fmi2GetStatus(f.c, fmi2DoStepStatus, &mut status),
            fmi2Discard
        );
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i),
            fmi2Discard
        );
        assert_eq!(
            fmi2GetStringStatus(f.c, fmi2PendingStatus, &mut st),
            fmi2Discard
        );
    }
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
}

#[test]
fn wrong_guid_and_model_exchange_are_refused() {
    let (c, log) = Fmu::try_new(
        "{00000000-0000-0000-0000-000000000000}",
        fmi2CoSimulation,
        None,
    );
    assert!(c.is_null());
    assert!(log.contains("does not match"), "{:?}", log.entries());
    assert_eq!(log.entries()[0].status, fmi2Error);
    assert_eq!(log.entries()[0].category, "logStatusError");
    let (c, log) = Fmu::try_new(GUID, fmi2ModelExchange, None);
    assert!(c.is_null());
    assert!(log.contains("Co-Simulation (1) only"));
    let (c, _) = Fmu::try_new(GUID, 7, None);
    assert!(c.is_null());
}

#[test]
fn bad_values_are_refused_and_not_stored() {
    let f = Fmu::new();
    // Getters are allowed from initialisation mode on; so are setters of parameters.
    f.enter();
    for (name, bad) in [
        ("net.meshSide", f64::NAN),
        ("net.meshSide", f64::INFINITY),
        ("net.meshSide", -0.05),
        ("net.meshSide", 0.0),
        ("twine.k1", 0.0),
        ("twine.k2", f64::NEG_INFINITY),
        ("loads.dragPerKnot", -1.0),
        ("solver.tolerance", 0.0),
        ("water.density", f64::NAN),
        ("flow.x", f64::NAN),
        ("flow.y", f64::INFINITY),
        ("opening.a", 0.0),
        ("opening.b", -0.8),
        ("opening.a", f64::NAN),
    ] {
        let before = f.real(name);
        f.log.clear();
        assert_eq!(f.set_real(&[(name, bad)]), fmi2Error, "{name} = {bad}");
        assert!(f.log.last().contains(name), "{name}: {:?}", f.log.entries());
        assert_eq!(
            f.real(name).to_bits(),
            before.to_bits(),
            "{name} kept its value"
        );
    }
    for (name, bad) in [
        ("net.meshesAround", -5),
        ("net.meshesAround", 2),
        ("net.meshesAlong", 0),
        ("opening.shape", 4),
        ("loads.model", 0),
        ("solver.method", 3),
        ("solver.maxIterations", 0),
        ("solver.maxIterations", -1),
    ] {
        let before = f.int(name);
        assert_eq!(f.set_int(&[(name, bad)]), fmi2Error, "{name} = {bad}");
        assert_eq!(f.int(name), before);
    }
    // One bad value in a call and nothing of that call is stored.
    assert_eq!(
        f.set_real(&[("flow.x", 2.0), ("opening.a", f64::NAN)]),
        fmi2Error
    );
    assert_eq!(f.real("flow.x"), 1.0);
    // The instance goes on normally afterwards.
    f.small_net();
    f.exit();
    assert_eq!(f.set_real(&[("flow.x", f64::NAN)]), fmi2Error);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    assert_eq!(
        f.int("solver.iterations"),
        0,
        "the refused NaN never reached the solver"
    );
}

#[test]
fn huge_nets_are_refused_with_a_message() {
    let f = Fmu::new();
    assert_eq!(
        f.set_int(&[("net.meshesAround", 100_000), ("net.meshesAlong", 100_000)]),
        fmi2OK
    );
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    // Refused from the mesh counts, before anything of that size is allocated.
    let m = f.log.last();
    assert!(
        m.contains("not enough memory: a net of 20000000001 knots")
            && m.contains("more than the memory limit of 2048 MB"),
        "{m}"
    );
    // The Error state: only reset (or a saved state) leads out.
    assert_eq!(f.step(0.0, 1.0), fmi2Error);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    f.small_net();
    f.init();
}

#[test]
fn freed_instances_are_refused_not_dereferenced() {
    let mut f = Fmu::small();
    let c = f.c;
    unsafe {
        fmi2FreeInstance(c);
        fmi2FreeInstance(c); // double free: ignored
        let mut x = 0.0;
        assert_eq!(fmi2GetReal(c, &vr("codend.x"), 1, &mut x), fmi2Error);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), fmi2Error);
    }
    f.c = null_mut(); // already freed; dropping f frees the NULL handle, which is ignored
}

#[test]
fn unsupported_functions_say_so() {
    let f = Fmu::small();
    unsafe {
        let mut x = 0.0;
        let order = 1;
        assert_eq!(
            fmi2SetRealInputDerivatives(f.c, &100, 1, &order, &1.0),
            fmi2Error
        );
        assert!(f.log.last().contains("canInterpolateInputs"));
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, &200, 1, &order, &mut x),
            fmi2Error
        );
        assert!(f.log.last().contains("maxOutputDerivativeOrder"));
    }
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
}
