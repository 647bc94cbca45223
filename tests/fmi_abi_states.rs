//! FMU states through the exported FMI 2.0 functions called in-process: saved, restored,
//! serialised and deserialised (into the same instance and into a fresh one, and from before
//! initialisation), and the steps that fail — an unreachable opening, a solve that cannot
//! converge, a huge flow — with the previous equilibrium kept for a restore. The integrity
//! checks of serialised states and the FMU's budgets: `tests/fmi_states.rs`.
//!
//! Nets: as in `tests/fmi_abi.rs`, 20 meshes around, 10 along, 0.25 m meshes (401 knots).

use codend::fmi::types::*;
use codend::fmi::*;
use fmi2Status::*;

mod fmi_log;
mod fmi_master;
use fmi_master::Fmu;

#[test]
fn an_unreachable_opening_is_discarded_and_the_saved_state_restores_exactly() {
    let f = Fmu::small();
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    let saved = f.get_state();
    let before = f.outputs();
    f.log.clear();
    // The net reaches N·l0/π = 20 · 0.25 / π = 1.59 m: 2 m is out of reach.
    assert_eq!(
        f.set_real(&[("opening.a", 2.0), ("opening.b", 2.0)]),
        fmi2OK
    );
    assert_eq!(f.step(1.0, 1.0), fmi2Discard);
    let entry = f.log.entries().last().cloned().unwrap();
    assert_eq!(entry.status, fmi2Discard);
    assert_eq!(entry.category, "logStatusDiscard");
    assert!(entry.text.contains("cannot be reached"), "{}", entry.text);
    let mut t = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    assert_eq!(t, 1.0);
    assert!(!f.boolean("solver.converged"));
    assert_eq!(
        f.real("codend.x"),
        before[0],
        "the previous equilibrium is kept"
    );
    // StepFailed: no further step before a restore.
    assert_eq!(f.step(1.0, 1.0), fmi2Error);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, saved) }, fmi2OK);
    assert_eq!(
        f.outputs(),
        before,
        "restoring gives back the previous equilibrium exactly"
    );
    assert_eq!(f.real("opening.a"), 0.8);
    // The next reasonable step succeeds.
    assert_eq!(f.set_real(&[("opening.a", 0.7)]), fmi2OK);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    assert!(f.boolean("solver.converged"));
    let mut s = saved;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, fmi2OK);
    assert!(s.is_null());
}

#[test]
fn a_solve_that_cannot_converge_is_discarded() {
    let f = Fmu::new();
    f.small_net();
    // A flat ellipse: its initial configuration (the mapped circle) is far from equilibrium.
    assert_eq!(
        f.set_real(&[("opening.a", 1.2), ("opening.b", 0.3)]),
        fmi2OK
    );
    // One Newton step per solve and no continuation: a large change cannot converge.
    assert_eq!(
        f.set_int(&[
            ("solver.maxIterations", 1),
            ("solver.maxContinuationDepth", 0)
        ]),
        fmi2OK
    );
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        // The first equilibrium cannot be reached in one iteration either.
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    assert!(
        f.log.last().contains("no first equilibrium"),
        "{}",
        f.log.last()
    );
    assert!(f.log.last().contains("iteration cap"), "{}", f.log.last());
}

#[test]
fn fmu_states_and_their_serialisation_round_trip() {
    let f = Fmu::small();
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    let s1 = f.get_state();
    let at_t1 = f.outputs();

    assert_eq!(f.set_real(&[("flow.x", 1.3), ("opening.b", 0.6)]), fmi2OK);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    let at_t2 = f.outputs();
    assert_ne!(at_t1, at_t2);

    // Restore, step again with the same inputs: identical outputs.
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s1) }, fmi2OK);
    assert_eq!(f.outputs(), at_t1);
    assert_eq!(f.real("flow.x"), 1.0, "inputs come back too");
    assert_eq!(f.set_real(&[("flow.x", 1.3), ("opening.b", 0.6)]), fmi2OK);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    assert_eq!(f.outputs(), at_t2);

    // Serialise, deserialise, restore: identical again, and the state can be set twice.
    let bytes = f.serialize(s1);
    let (status, s2) = f.deserialize(&bytes);
    assert_eq!(status, fmi2OK);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s2) }, fmi2OK);
    assert_eq!(f.outputs(), at_t1);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s2) }, fmi2OK);
    assert_eq!(f.outputs(), at_t1);
    assert_eq!(f.serialize(s2), bytes, "serialisation is deterministic");

    // Overwriting a state in place with fmi2GetFMUstate.
    let mut s = s2;
    assert_eq!(f.set_real(&[("flow.x", 1.3), ("opening.b", 0.6)]), fmi2OK);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, fmi2OK);
    assert_eq!(s, s2);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s1) }, fmi2OK);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, fmi2OK);
    assert_eq!(f.outputs(), at_t2);

    // A serialised state carries its parameters: a fresh instance with other parameters, not
    // even initialised, takes it and goes on from it.
    let g = Fmu::new();
    let (status, sg) = g.deserialize(&bytes);
    assert_eq!(status, fmi2OK);
    assert_eq!(
        unsafe { fmi2SetFMUstate(g.c, sg) },
        fmi2OK,
        "{:?}",
        g.log.entries()
    );
    assert_eq!(g.outputs(), at_t1);
    assert_eq!(g.int("net.meshesAround"), 20);
    assert_eq!(g.set_real(&[("flow.x", 1.3), ("opening.b", 0.6)]), fmi2OK);
    assert_eq!(g.step(1.0, 1.0), fmi2OK);
    assert_eq!(g.outputs(), at_t2);

    // Bad bytes and bad sizes are refused.
    let mut corrupt = bytes.clone();
    corrupt[40] ^= 0xff;
    assert_eq!(f.deserialize(&corrupt).0, fmi2Error);
    assert_eq!(f.deserialize(&bytes[..bytes.len() - 1]).0, fmi2Error);
    assert_eq!(f.deserialize(b"hello").0, fmi2Error);
    let mut small = vec![0 as fmi2Byte; 10];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.c, s1, small.as_mut_ptr(), small.len()) },
        fmi2Error
    );
    // A longer buffer is fine (masters may hand back what they allocated).
    let mut longer = bytes.clone();
    longer.extend_from_slice(&[0; 16]);
    assert_eq!(f.deserialize(&longer).0, fmi2OK);

    // Freeing: twice is harmless (the pointer is NULLed), a foreign pointer is refused.
    let mut s = s1;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, fmi2OK);
    assert!(s.is_null());
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, fmi2OK);
    assert_eq!(
        unsafe { fmi2SetFMUstate(f.c, s1) },
        fmi2Error,
        "a freed state is refused"
    );
    let mut foreign = 0x1000 as fmi2FMUstate;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut foreign) }, fmi2Error);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, foreign) }, fmi2Error);
    // States of one instance are not states of another.
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s2) }, fmi2Error);
}

#[test]
fn a_state_saved_before_initialisation_goes_back_there() {
    let f = Fmu::new();
    f.small_net();
    let before = f.get_state();
    f.init();
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, before) }, fmi2OK);
    // Instantiated again: parameters may be set, outputs are not there yet.
    assert_eq!(f.set_int(&[("net.meshesAround", 24)]), fmi2OK);
    f.init();
    assert_eq!(f.int("net.nodes"), 24 * 20 + 1);
}

#[test]
fn a_huge_flow_is_discarded_with_finite_outputs() {
    let f = Fmu::small();
    let saved = f.get_state();
    let before = f.outputs();
    // Finite, so the setter takes it; its loads overflow and no continuation step helps.
    assert_eq!(f.set_real(&[("flow.x", 1e300)]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2Discard);
    assert!(
        f.log.last().contains("no equilibrium reached"),
        "{}",
        f.log.last()
    );
    assert!(f.outputs().iter().all(|x| x.is_finite()));
    assert_eq!(f.outputs()[..12], before[..12]);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, saved) }, fmi2OK);
    assert_eq!(f.outputs(), before);
    assert_eq!(f.set_real(&[("flow.x", 1.5)]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
}
