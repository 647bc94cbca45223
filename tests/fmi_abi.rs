//! The exported FMI 2.0 functions called in-process, as a master would through the shared
//! library: a full life cycle on a small net, steps that must continue in time, outputs in
//! initialisation mode, two instances, reset, a net file in the resources folder, what reaches
//! the logger, directional derivatives, and the shipped description and C layouts. The calls
//! the FMU refuses: `tests/fmi_abi_refusals.rs`; FMU states and discarded steps:
//! `tests/fmi_abi_states.rs`.
//!
//! Nets: 20 meshes around, 10 along, 0.25 m meshes — the paper net's reach (N·l0/π = 1.59 m)
//! with 401 knots instead of 10,401, so every test runs in milliseconds.

use codend::fmi::types::*;
use codend::fmi::*;
use std::ffi::{c_void, CStr};
use std::ptr::null;

use fmi2Status::*;

mod fmi_log;
mod fmi_master;
use fmi_master::{vr, Fmu};

#[test]
fn version_and_platform() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
    }
}

#[test]
fn full_life_cycle_on_a_small_net() {
    let f = Fmu::small();
    assert_eq!(f.int("net.nodes"), 20 * 20 + 1);
    assert_eq!(f.int("net.twines"), 2 * 20 * 20);
    assert!(f.boolean("solver.converged"));
    // The circle's initial configuration is the axisymmetric sector equilibrium, already within
    // tolerance, so the first solve may take no iteration; its residual is what must hold.
    assert!(
        f.real("solver.residual") <= 1e-6,
        "the first equilibrium meets solver.tolerance"
    );
    // Paper loads: 0.03 N on each of the 20 × 19 + 1 free knots, all along +x at 1 m/s;
    // at equilibrium the opening carries it all, up to the residual of each free knot.
    let free = (20 * 19 + 1) as f64;
    let tolerance = free * 1e-6; // N: solver.tolerance on each free knot
    assert!((f.real("drag.x") - 0.03 * free).abs() < tolerance);
    assert!(f.real("solver.residual") <= 1e-6);
    assert!(f.real("codend.x") > 0.0);
    assert!(f.real("net.length") >= f.real("codend.x"));
    assert!(f.real("stretch.max") > 1.0);

    // An unchanged step does no solve.
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    assert_eq!(f.int("solver.iterations"), 0);
    assert_eq!(f.int("solver.substeps"), 0);
    assert_eq!(f.real("solver.solveTime"), 0.0);

    // A changed flow is solved; drag ∝ U² under the paper's loads.
    let drag1 = f.real("drag.x");
    assert_eq!(f.set_real(&[("flow.x", 1.5)]), fmi2OK);
    assert_eq!(f.step(0.5, 0.5), fmi2OK);
    assert!(f.int("solver.iterations") > 0);
    assert!((f.real("drag.x") - drag1 * 2.25).abs() < 2.25 * tolerance);

    let mut t = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    assert_eq!(t, 1.0);
    let mut terminated = -1;
    assert_eq!(
        unsafe { fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut terminated) },
        fmi2OK
    );
    assert_eq!(terminated, fmi2False);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, fmi2OK);
    // Outputs can still be read after termination.
    assert!(f.real("codend.x") > 0.0);
}

#[test]
fn steps_must_continue_from_the_last_communication_point() {
    let f = Fmu::small();
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    f.log.clear();
    assert_eq!(f.step(0.5, 0.1), fmi2Error);
    assert!(f.log.contains("does not continue"), "{:?}", f.log.entries());
    assert_eq!(f.step(0.1, 0.0), fmi2Error);
    assert_eq!(f.step(0.1, -1.0), fmi2Error);
    assert_eq!(f.step(0.1, f64::NAN), fmi2Error);
    // Rounding of the master's time arithmetic is accepted; the refused steps changed nothing.
    assert_eq!(f.step(0.1 + 1e-15, 0.2), fmi2OK);
}

#[test]
fn two_instances_are_independent() {
    let a = Fmu::small();
    let b = Fmu::new();
    assert_eq!(
        b.set_int(&[("net.meshesAround", 24), ("net.meshesAlong", 8)]),
        fmi2OK
    );
    assert_eq!(
        b.set_real(&[("net.meshSide", 0.25), ("opening.a", 0.6)]),
        fmi2OK
    );
    b.init();
    assert_eq!(a.int("net.nodes"), 401);
    assert_eq!(b.int("net.nodes"), 24 * 16 + 1);
    let a0 = a.outputs();
    let b0 = b.outputs();
    assert_ne!(a0, b0);
    assert_eq!(b.set_real(&[("flow.x", 2.0)]), fmi2OK);
    assert_eq!(b.step(0.0, 1.0), fmi2OK);
    assert_eq!(a.step(0.0, 1.0), fmi2OK);
    // b's step did not touch a, and a's own step did no solve.
    assert_eq!(a.outputs()[..12], a0[..12]);
    assert_eq!(a.int("solver.iterations"), 0);
    assert_ne!(b.outputs(), b0);
}

#[test]
fn reset_goes_back_to_instantiated() {
    let f = Fmu::small();
    assert_eq!(f.set_real(&[("flow.x", 1.2)]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    let mut x = 0.0;
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &vr("codend.x"), 1, &mut x) },
        fmi2Error
    );
    assert!(f.log.last().contains("not allowed in state Instantiated"));
    f.enter();
    assert_eq!(f.real("flow.x"), 1.0);
    assert_eq!(f.int("net.meshesAround"), 100);
    f.small_net();
    f.exit();
    let g = Fmu::small();
    assert_eq!(
        f.outputs(),
        g.outputs(),
        "a reset instance equals a fresh one"
    );
}

#[test]
fn messages_pass_percent_signs_through_a_format() {
    let f = Fmu::new();
    f.small_net();
    assert_eq!(f.set_string("net.file", "no%such%file%s%n.json"), fmi2OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    let entry = f.log.entries().last().cloned().unwrap();
    assert_eq!(
        entry.format, "%s",
        "the message is an argument, never the format"
    );
    assert!(
        entry.text.contains("no%such%file%s%n.json"),
        "{}",
        entry.text
    );
    assert!(entry.text.contains("no resources folder"), "{}", entry.text);
    assert_eq!(entry.category, "logStatusError");
    // Every message the FMU sent used the "%s" format.
    assert!(f.log.entries().iter().all(|e| e.format == "%s"));
}

#[test]
fn solver_iterations_are_logged_only_when_asked() {
    let f = Fmu::small();
    assert!(
        !f.log
            .entries()
            .iter()
            .any(|e| e.category == "logNonlinearSystems"),
        "debug categories are off without loggingOn"
    );
    let names = [c"logNonlinearSystems".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, names.as_ptr()) },
        fmi2OK
    );
    assert_eq!(f.set_real(&[("flow.x", 1.1)]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    let lines: Vec<_> = f
        .log
        .entries()
        .into_iter()
        .filter(|e| e.category == "logNonlinearSystems")
        .collect();
    assert!(
        lines.iter().any(|e| e.text.starts_with("iteration ")),
        "{lines:?}"
    );
    assert!(lines.iter().any(|e| e.text.contains("residual")));
    assert!(lines.iter().all(|e| e.status == fmi2OK));
    let unknown = [c"logEverythingPlease".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, unknown.as_ptr()) },
        fmi2Error
    );
    assert!(f.log.last().contains("unknown log category"));
    // All off, errors included, when the master says so.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 0, null()) },
        fmi2OK
    );
    f.log.clear();
    assert_eq!(f.set_real(&[("flow.x", f64::NAN)]), fmi2Error);
    assert!(f.log.entries().is_empty());
}

#[test]
fn a_relative_net_file_resolves_against_the_resources_folder() {
    let dir = std::env::temp_dir().join(format!("codend fmi test {}", std::process::id()));
    let resources = dir.join("resources");
    std::fs::create_dir_all(&resources).unwrap();
    std::fs::write(
        resources.join(codend::package::EXAMPLE_NET),
        codend::package::example_net_json(),
    )
    .unwrap();
    // A file URI with a percent-encoded space and a trailing slash, as masters send it.
    let uri = format!(
        "file://{}/",
        resources.display().to_string().replace(' ', "%20")
    );
    let f = Fmu::with_resources(Some(&uri));
    assert_eq!(
        f.set_string("net.file", codend::package::EXAMPLE_NET),
        fmi2OK
    );
    f.init();
    let mut s: fmi2String = null();
    assert_eq!(
        unsafe { fmi2GetString(f.c, &vr("net.file"), 1, &mut s) },
        fmi2OK
    );
    assert_eq!(
        unsafe { CStr::from_ptr(s) }.to_str().unwrap(),
        codend::package::EXAMPLE_NET
    );
    assert_eq!(f.int("net.nodes"), 401);
    // The example file is the generated net: at the same inputs, the same equilibrium. Both
    // converged to solver.tolerance = 1e-6 N per knot from different starts; a residual that
    // small moves knots by far less than 1e-6 m on twines of stiffness k1/l0 ≈ 1.1e4 N/m.
    let g = Fmu::small();
    assert!((f.real("codend.x") - g.real("codend.x")).abs() < 1e-6);
    // The opening force equals the total load up to the sum of the free knots' residuals.
    let free_knots = (20 * 19 + 1) as f64;
    assert!((f.real("drag.x") - g.real("drag.x")).abs() < 2.0 * free_knots * 1e-6);
    // A file net follows the opening inputs too (its fixed knots are scaled).
    assert_eq!(f.set_real(&[("opening.a", 0.7)]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    assert!(f.int("solver.iterations") > 0);
    std::fs::remove_dir_all(&dir).unwrap();

    // A missing file is an initialisation error naming it.
    let h = Fmu::with_resources(Some(&uri));
    assert_eq!(h.set_string("net.file", "missing.json"), fmi2OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(h.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(h.c), fmi2Error);
    }
    assert!(h.log.last().contains("missing.json"), "{}", h.log.last());
}

#[test]
fn outputs_in_initialization_mode_are_computed_on_demand() {
    let f = Fmu::new();
    f.small_net();
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK) };
    let x1 = f.real("codend.x");
    assert!(x1 > 0.0);
    // A changed input in initialisation mode moves the equilibrium for the next read.
    assert_eq!(f.set_real(&[("flow.x", 1.5)]), fmi2OK);
    let x2 = f.real("codend.x");
    assert_ne!(x1, x2);
    // A changed parameter rebuilds the net.
    assert_eq!(f.set_int(&[("net.meshesAlong", 8)]), fmi2OK);
    assert_eq!(f.int("net.nodes"), 20 * 16 + 1);
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK) };
    assert_eq!(f.int("net.nodes"), 20 * 16 + 1);
}

#[test]
fn the_shipped_model_description_is_the_one_the_code_was_built_from() {
    assert!(MODEL_DESCRIPTION.contains(&format!("guid=\"{GUID}\"")));
    assert!(!MODEL_DESCRIPTION.contains("guid=\"@GUID@\""));
    assert!(MODEL_DESCRIPTION.contains(&format!("modelIdentifier=\"{MODEL_IDENTIFIER}\"")));
    for v in codend::fmi::variables::VARIABLES.iter() {
        assert!(
            MODEL_DESCRIPTION.contains(&format!(
                "name=\"{}\" valueReference=\"{}\"",
                v.name, v.value_reference
            )),
            "{}",
            v.name
        );
    }
}

#[test]
fn c_layouts_are_those_of_the_header() {
    // tests/c/check_prototypes.c asserts the same numbers on the C side.
    use std::mem::{offset_of, size_of};
    assert_eq!(size_of::<fmi2Status>(), size_of::<std::ffi::c_int>());
    assert_eq!(size_of::<fmi2Boolean>(), size_of::<std::ffi::c_int>());
    assert_eq!(size_of::<fmi2CallbackFunctions>(), 40);
    assert_eq!(offset_of!(fmi2CallbackFunctions, logger), 0);
    assert_eq!(offset_of!(fmi2CallbackFunctions, allocateMemory), 8);
    assert_eq!(offset_of!(fmi2CallbackFunctions, freeMemory), 16);
    assert_eq!(offset_of!(fmi2CallbackFunctions, stepFinished), 24);
    assert_eq!(offset_of!(fmi2CallbackFunctions, componentEnvironment), 32);
    assert_eq!(
        size_of::<Option<fmi2CallbackLogger>>(),
        size_of::<*const c_void>()
    );
}

#[test]
fn directional_derivatives_through_the_c_abi() {
    let f = Fmu::small();
    unsafe {
        // d codend.x / d flow.x and d drag.x / d flow.x in one call: finite, drag grows.
        let (unknowns, knowns) = ([200u32, 203], [100u32]);
        let mut dv = [f64::NAN; 2];
        assert_eq!(
            fmi2GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                1,
                &1.0,
                dv.as_mut_ptr()
            ),
            fmi2OK
        );
        assert!(dv.iter().all(|v| v.is_finite()) && dv[1] > 0.0, "{dv:?}");
        // Linear in dvKnown: twice the direction, twice the derivative (the same solve).
        let mut twice = [0.0; 2];
        assert_eq!(
            fmi2GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                1,
                &2.0,
                twice.as_mut_ptr()
            ),
            fmi2OK
        );
        // The tangent solve's own accuracy (relative 1e-12) bounds the difference.
        assert!(
            (twice[1] - 2.0 * dv[1]).abs() <= 1e-9 * dv[1].abs(),
            "{twice:?} {dv:?}"
        );
        let mut x = 0.0;
        // solver.residual (209) is bookkeeping, not a smooth output.
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &209, 1, &100, 1, &1.0, &mut x),
            fmi2Error
        );
        assert!(f.log.last().contains("no derivative"), "{}", f.log.last());
        // twine.k1 (5) is a parameter, not an input.
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &200, 1, &5, 1, &1.0, &mut x),
            fmi2Error
        );
        assert!(f.log.last().contains("not an input"), "{}", f.log.last());
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &9999, 1, &100, 1, &1.0, &mut x),
            fmi2Error
        );
        assert!(
            f.log.last().contains("unknown value reference 9999"),
            "{}",
            f.log.last()
        );
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, std::ptr::null(), 1, &100, 1, &1.0, &mut x),
            fmi2Error
        );
        assert!(
            f.log.last().contains("vUnknown_ref[] is NULL"),
            "{}",
            f.log.last()
        );
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &200, 1, &100, 1, &f64::NAN, &mut x),
            fmi2Error
        );
        assert!(f.log.last().contains("finite"), "{}", f.log.last());
    }
}
