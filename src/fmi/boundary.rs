//! The call boundary every export goes through: the handle check (only live instances are
//! dereferenced), the state machine (the table of `machine.rs` applied before the call and
//! the Error state entered after a broken one), and the panic boundary (a panic becomes
//! `fmi2Error` plus a logged message, never an unwind across the C ABI, and never a line on
//! stderr).

use super::failure::Outcome;
use super::instance::Instance;
use super::logger::Category;
use super::machine::{Function, Machine};
use super::types::*;
use std::cell::{Cell, RefCell};
use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};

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
