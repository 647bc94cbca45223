//! A small in-process master for the C-ABI tests (`tests/fmi_abi*.rs`, `tests/fmi_states.rs`)
//! and the FMU-level timings of the work-precision benchmark
//! (`benches/work_precision/fmu_timings.rs`): one instance with a capturing logger (or none),
//! typed getters and setters by variable name, the life cycle, FMU states and their bytes.

#![allow(dead_code)] // each test crate and the benchmark use a different part

use crate::fmi_log::{logger, Log};
use codend::fmi::types::*;
use codend::fmi::variables::by_name;
use codend::fmi::*;
use std::ffi::{c_void, CStr, CString};
use std::ptr::{null, null_mut};

use fmi2Status::*;

pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

pub fn vr(name: &str) -> fmi2ValueReference {
    by_name(name)
        .unwrap_or_else(|| panic!("{name} is not a variable"))
        .value_reference
}

pub fn callbacks(log: &Log) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: Some(logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    })
}

impl Fmu {
    pub fn try_new(
        guid: &str,
        kind: fmi2Type,
        resources: Option<&str>,
    ) -> (fmi2Component, Box<Log>) {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let guid = CString::new(guid).unwrap();
        let resources = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                c"test".as_ptr(),
                kind,
                guid.as_ptr(),
                resources.as_ref().map_or(null(), |r| r.as_ptr()),
                &*cb,
                fmi2False,
                fmi2False,
            )
        };
        // The FMU copies the callback table; dropping ours early shows it does not keep it.
        drop(cb);
        (c, log)
    }

    pub fn new() -> Fmu {
        Self::with_resources(None)
    }

    pub fn with_resources(resources: Option<&str>) -> Fmu {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        Self::instantiate(c"test", resources, log, cb)
    }

    /// An instance without a logger (`logger` null), as a master that does not listen makes
    /// it: the FMU formats no messages, and `log` stays empty. The benchmark times this one.
    pub fn without_logger(instance_name: &CStr) -> Fmu {
        let cb = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        });
        Self::instantiate(instance_name, None, Box::default(), cb)
    }

    /// A co-simulation instance of this FMU's GUID; the `Fmu` keeps the callback table and the
    /// log its logger (if any) writes to.
    fn instantiate(
        instance_name: &CStr,
        resources: Option<&str>,
        log: Box<Log>,
        cb: Box<fmi2CallbackFunctions>,
    ) -> Fmu {
        let resources = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                instance_name.as_ptr(),
                fmi2CoSimulation,
                CString::new(GUID).unwrap().as_ptr(),
                resources.as_ref().map_or(null(), |r| r.as_ptr()),
                &*cb,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", log.entries());
        Fmu {
            c,
            log,
            _callbacks: cb,
        }
    }

    /// A small net, initialised (first equilibrium computed).
    pub fn small() -> Fmu {
        let f = Fmu::new();
        f.small_net();
        f.init();
        f
    }

    pub fn small_net(&self) {
        assert_eq!(
            self.set_int(&[("net.meshesAround", 20), ("net.meshesAlong", 10)]),
            fmi2OK
        );
        assert_eq!(self.set_real(&[("net.meshSide", 0.25)]), fmi2OK);
    }

    pub fn init(&self) {
        self.enter();
        self.exit();
    }

    pub fn enter(&self) {
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
        }
    }

    pub fn exit(&self) {
        assert_eq!(self.try_exit(), fmi2OK, "{:?}", self.log.entries());
    }

    /// `fmi2ExitInitializationMode`, its status unchecked.
    pub fn try_exit(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }

    pub fn set_real(&self, pairs: &[(&str, f64)]) -> fmi2Status {
        let vrs: Vec<_> = pairs.iter().map(|(n, _)| vr(n)).collect();
        let values: Vec<_> = pairs.iter().map(|(_, v)| *v).collect();
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_int(&self, pairs: &[(&str, i32)]) -> fmi2Status {
        let vrs: Vec<_> = pairs.iter().map(|(n, _)| vr(n)).collect();
        let values: Vec<_> = pairs.iter().map(|(_, v)| *v).collect();
        unsafe { fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_string(&self, name: &str, value: &str) -> fmi2Status {
        let value = CString::new(value).unwrap();
        let p = value.as_ptr();
        unsafe { fmi2SetString(self.c, &vr(name), 1, &p) }
    }

    pub fn real(&self, name: &str) -> f64 {
        let mut x = f64::NAN;
        let status = unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut x) };
        assert_eq!(status, fmi2OK, "get {name}: {}", self.log.last());
        x
    }

    pub fn int(&self, name: &str) -> i32 {
        let mut x = -12345;
        let status = unsafe { fmi2GetInteger(self.c, &vr(name), 1, &mut x) };
        assert_eq!(status, fmi2OK, "get {name}: {}", self.log.last());
        x
    }

    pub fn boolean(&self, name: &str) -> bool {
        let mut x = -1;
        let status = unsafe { fmi2GetBoolean(self.c, &vr(name), 1, &mut x) };
        assert_eq!(status, fmi2OK, "get {name}: {}", self.log.last());
        x != fmi2False
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2False) }
    }

    /// A step after which this master will not set an FMU state from before it
    /// (`noSetFMUStatePriorCurrentPoint` true), as a master that never rolls back steps.
    pub fn step_without_rollback(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    /// Every output and calculated parameter except the wall-clock solve time.
    pub fn outputs(&self) -> Vec<f64> {
        let reals = [
            "codend.x",
            "codend.y",
            "codend.z",
            "drag.x",
            "drag.y",
            "drag.z",
            "stretch.max",
            "tension.max",
            "solver.residual",
            "net.length",
            "net.maxRadius",
            "energy",
        ];
        let ints = [
            "solver.iterations",
            "solver.substeps",
            "solver.slackTwines",
            "net.nodes",
            "net.twines",
        ];
        let mut out: Vec<f64> = reals.iter().map(|n| self.real(n)).collect();
        out.extend(ints.iter().map(|n| f64::from(self.int(n))));
        out.push(f64::from(u8::from(self.boolean("solver.converged"))));
        out
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, fmi2OK);
        assert!(!s.is_null());
        s
    }

    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) },
            fmi2OK
        );
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr(), size) },
            fmi2OK
        );
        bytes.into_iter().map(|b| b as u8).collect()
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        let status =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        (status, s)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}
