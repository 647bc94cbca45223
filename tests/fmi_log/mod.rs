//! A capturing FMI logger shared by the in-process C-ABI tests (`tests/fmi_*.rs`) and, as the
//! master of `tests/fmi_master` needs it, the work-precision benchmark.
//!
//! Stable Rust cannot define a C-variadic function, so the logger is a plain six-argument
//! function: the FMU always calls the logger with the format "%s" and one string argument,
//! which the System V x86-64 and AAPCS64 (Linux) conventions pass exactly as a non-variadic
//! sixth pointer argument. Each entry keeps the format, so tests can check it is "%s".

#![allow(dead_code)] // each test crate and the benchmark use a different part

use codend::fmi::types::*;
use std::ffi::{c_char, CStr};
use std::sync::Mutex;

#[derive(Clone, Debug)]
pub struct Entry {
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub text: String,
}

/// The entries logged so far; pass `&Log` as the component environment.
#[derive(Default)]
pub struct Log(Mutex<Vec<Entry>>);

impl Log {
    pub fn entries(&self) -> Vec<Entry> {
        self.0.lock().unwrap().clone()
    }
    pub fn take(&self) -> Vec<Entry> {
        std::mem::take(&mut *self.0.lock().unwrap())
    }
    pub fn clear(&self) {
        self.0.lock().unwrap().clear();
    }
    pub fn contains(&self, needle: &str) -> bool {
        self.entries().iter().any(|e| e.text.contains(needle))
    }
    pub fn last(&self) -> String {
        self.entries()
            .last()
            .map(|e| e.text.clone())
            .unwrap_or_default()
    }
}

unsafe extern "C" fn capture(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    argument: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    let format = s(format);
    // Only "%s" is ever sent; anything else would be a format string the test cannot expand.
    let text = if format == "%s" {
        s(argument)
    } else {
        format.clone()
    };
    log.0.lock().unwrap().push(Entry {
        status,
        category: s(category),
        format,
        text,
    });
}

/// The capturing logger as an `fmi2CallbackLogger`.
pub fn logger() -> fmi2CallbackLogger {
    type Plain = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const c_char,
    );
    // SAFETY: see the module comment: same registers for the fixed arguments and the single
    // string argument on the platforms the FMU ships for.
    unsafe { std::mem::transmute::<Plain, fmi2CallbackLogger>(capture) }
}
