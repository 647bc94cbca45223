//! Helpers of the bad-input tests (`tests/bad_input.rs`, `tests/bad_input_scenes.rs`): running
//! a call so that a panic fails the test naming the input, checking that an error's message
//! names what was bad, and the small valid nets the tests spoil.

use crate::common;
use codend::net::{CodendSpec, Twine};
use nalgebra::Vector3;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `f`, turning a panic into a test failure that names the input.
pub fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{what}: the library panicked instead of returning an error: {msg}")
        }
    }
}

/// Asserts the error's message contains each fragment.
pub fn assert_names(message: &str, fragments: &[&str], what: &str) {
    for f in fragments {
        assert!(
            message.contains(f),
            "{what}: message {message:?} does not mention {f:?}"
        );
    }
}

/// Two free knots hanging from a fixed one: a valid little net to spoil.
pub fn triangle() -> (Vec<Vector3<f64>>, Vec<Twine>, Vec<bool>) {
    let nodes = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, 0.8, 0.0),
    ];
    let twine = |a, b| Twine {
        a,
        b,
        rest_length: 1.0,
    };
    (
        nodes,
        vec![twine(0, 1), twine(1, 2), twine(2, 0)],
        vec![true, false, false],
    )
}

pub fn small_spec() -> CodendSpec {
    common::small_spec()
}
