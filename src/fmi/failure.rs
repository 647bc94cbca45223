//! What a call that did not succeed returns: the status, the message for the logger, and
//! whether the instance enters the Error state.

use super::types::*;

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
