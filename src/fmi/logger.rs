//! Messages to the master through its logger callback, filtered by category.
//!
//! The callback is variadic and treats `message` as a printf format: the text always goes as
//! the argument of a `"%s"` format, so a `%` in it is printed as is and never read as a
//! conversion. Nothing is ever written to stdout or stderr.
//!
//! Filtering: the status categories (`logStatusWarning`, `logStatusDiscard`, `logStatusError`,
//! `logStatusFatal`) are on from `fmi2Instantiate`, so failures reach the master even without
//! debug logging; the debug categories (`logNonlinearSystems`, `logSingularLinearSystems`)
//! follow `loggingOn`. `fmi2SetDebugLogging(on, 0, NULL)` sets every category; with a list it
//! sets the listed ones; `logAll` lets everything through.

use super::types::*;
use super::variables::LOG_CATEGORIES;
use std::ffi::{CStr, CString};

/// The categories the FMU logs under (each is declared in modelDescription.xml; a unit test
/// checks it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    NonlinearSystems,
    SingularLinearSystems,
    All,
}

impl Category {
    pub const ALL: [Category; 7] = [
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
        Category::NonlinearSystems,
        Category::SingularLinearSystems,
        Category::All,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Category::StatusWarning => "logStatusWarning",
            Category::StatusDiscard => "logStatusDiscard",
            Category::StatusError => "logStatusError",
            Category::StatusFatal => "logStatusFatal",
            Category::NonlinearSystems => "logNonlinearSystems",
            Category::SingularLinearSystems => "logSingularLinearSystems",
            Category::All => "logAll",
        }
    }

    fn c_name(self) -> &'static CStr {
        match self {
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
            Category::NonlinearSystems => c"logNonlinearSystems",
            Category::SingularLinearSystems => c"logSingularLinearSystems",
            Category::All => c"logAll",
        }
    }

    /// The category a failure with this status is logged under.
    pub fn of_status(status: fmi2Status) -> Category {
        match status {
            fmi2Status::fmi2Warning => Category::StatusWarning,
            fmi2Status::fmi2Discard => Category::StatusDiscard,
            fmi2Status::fmi2Fatal => Category::StatusFatal,
            _ => Category::StatusError,
        }
    }

    fn is_status(self) -> bool {
        matches!(
            self,
            Category::StatusWarning
                | Category::StatusDiscard
                | Category::StatusError
                | Category::StatusFatal
        )
    }

    fn by_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The master's logger plus the category switches of one instance.
pub struct Logger {
    callback: Option<fmi2CallbackLogger>,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; Category::ALL.len()],
}

impl Logger {
    /// A logger for `instance_name`; `callback` may be absent (then nothing is logged).
    pub fn new(
        callback: Option<fmi2CallbackLogger>,
        environment: fmi2ComponentEnvironment,
        instance_name: &CStr,
        logging_on: bool,
    ) -> Self {
        let mut enabled = [false; Category::ALL.len()];
        for (flag, category) in enabled.iter_mut().zip(Category::ALL) {
            *flag = category.is_status() || (logging_on && category != Category::All);
        }
        Logger {
            callback,
            environment,
            instance_name: instance_name.to_owned(),
            enabled,
        }
    }

    /// Whether a message of this category would reach the master (check before formatting
    /// expensive messages).
    pub fn enabled(&self, category: Category) -> bool {
        self.callback.is_some()
            && (self.enabled[category as usize] || self.enabled[Category::All as usize])
    }

    /// Sends `message` if its category is enabled.
    pub fn log(&self, category: Category, status: fmi2Status, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let Some(callback) = self.callback else {
            return;
        };
        let text = CString::new(message.replace('\0', "\\0")).expect("NULs replaced");
        // SAFETY: the callback is the master's logger, called with valid C strings that live
        // across the call; "%s" consumes exactly the one variadic argument given.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }

    /// `fmi2SetDebugLogging`: every category when `categories` is empty, else the listed ones.
    /// An unknown name changes nothing and is reported.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; Category::ALL.len()];
            return Ok(());
        }
        let mut chosen = Vec::with_capacity(categories.len());
        for name in categories {
            match Category::by_name(name) {
                Some(c) => chosen.push(c),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return Err(format!(
                        "unknown log category {name:?}; the FMU has {}",
                        known.join(", ")
                    ));
                }
            }
        }
        for c in chosen {
            self.enabled[c as usize] = on;
        }
        Ok(())
    }
}

/// Logs through a bare callback before an instance exists (fmi2Instantiate failures).
pub fn log_without_instance(
    callback: Option<fmi2CallbackLogger>,
    environment: fmi2ComponentEnvironment,
    instance_name: &CStr,
    message: &str,
) {
    Logger::new(callback, environment, instance_name, false).log(
        Category::StatusError,
        fmi2Status::fmi2Error,
        message,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_category_is_declared_in_the_model_description() {
        for c in Category::ALL {
            assert!(
                LOG_CATEGORIES.iter().any(|(name, _)| *name == c.name()),
                "{} is not in modelDescription.xml",
                c.name()
            );
        }
        assert_eq!(LOG_CATEGORIES.len(), Category::ALL.len());
    }
}
