//! The getters and setters, one typed path for every FMI type: every value reference is
//! checked before anything is read or written, and one refused value stores nothing.

use super::*;
use crate::fmi::value::Scalar;
use std::ffi::CStr;

impl Instance {
    pub(super) fn lookup(
        &self,
        kind: Kind,
        vr: fmi2ValueReference,
    ) -> Result<&'static Variable, Failure> {
        let v = by_value_reference(vr)
            .ok_or_else(|| Failure::error(format!("unknown value reference {vr}")))?;
        if v.kind != kind {
            return Err(Failure::error(format!(
                "value reference {vr} is {} of type {}, not {}",
                v.name,
                v.kind.name(),
                kind.name()
            )));
        }
        Ok(v)
    }

    /// Checks the references of a get and prepares the equilibrium the outputs come from.
    pub(super) fn prepare_get(
        &mut self,
        kind: Kind,
        vrs: &[fmi2ValueReference],
    ) -> Result<(), Failure> {
        let mut computed = false;
        for &vr in vrs {
            let v = self.lookup(kind, vr)?;
            computed |= matches!(v.role, Role::Output(_) | Role::Calculated(_));
        }
        if computed {
            if self.machine == Machine::InitializationMode {
                // Outputs in initialisation mode are those of the current parameters and inputs.
                self.ensure_equilibrium().map_err(Failure::error)?;
            } else if self.built.is_none() {
                return Err(Failure::error(
                    "no equilibrium to read outputs from: the initialisation failed",
                ));
            }
        }
        Ok(())
    }

    /// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`: the values of `vrs` into `out`.
    pub fn get<T: Scalar>(&mut self, vrs: &[fmi2ValueReference], out: &mut [T::C]) -> Outcome {
        self.prepare_get(T::KIND, vrs)?;
        for (&vr, slot) in vrs.iter().zip(out) {
            if let Some(c) = T::to_c(&self.read(by_value_reference(vr).expect("checked"))) {
                *slot = c;
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// The strings point into the instance and stay valid until the value is set again or
    /// the instance is reset or freed.
    pub fn get_string(&mut self, vrs: &[fmi2ValueReference], out: &mut [fmi2String]) -> Outcome {
        self.prepare_get(Kind::String, vrs)?;
        for (&vr, slot) in vrs.iter().zip(out) {
            let v = by_value_reference(vr).expect("checked");
            let index = match v.role {
                Role::Parameter(p) => p.index(),
                Role::Input(i) => i.index(),
                Role::Output(_) | Role::Calculated(_) => continue,
            };
            if let Value::String(s) = &self.values[index] {
                *slot = s.as_ptr();
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`: `values` into `vrs`.
    pub fn set<T: Scalar>(&mut self, vrs: &[fmi2ValueReference], values: &[T::C]) -> Outcome {
        self.store(T::KIND, vrs, values.iter().map(|&c| T::from_c(c)).collect())
    }

    /// `fmi2SetString`, the C strings already read by the export.
    pub fn set_strings(&mut self, vrs: &[fmi2ValueReference], values: &[&CStr]) -> Outcome {
        let values = values
            .iter()
            .map(|s| Value::String((*s).to_owned()))
            .collect();
        self.store(Kind::String, vrs, values)
    }

    /// Sets values after checking all of them: one refused value and nothing is stored.
    fn store(&mut self, kind: Kind, vrs: &[fmi2ValueReference], values: Vec<Value>) -> Outcome {
        let mut targets = Vec::with_capacity(vrs.len());
        for (&vr, value) in vrs.iter().zip(values) {
            let v = self.lookup(kind, vr)?;
            let index = match v.role {
                Role::Parameter(p) => {
                    if !matches!(
                        self.machine,
                        Machine::Instantiated | Machine::InitializationMode
                    ) {
                        return Err(Failure::error(format!(
                            "{} is a fixed parameter: it can be set only before \
                             fmi2ExitInitializationMode",
                            v.name
                        )));
                    }
                    p.index()
                }
                Role::Input(i) => i.index(),
                Role::Output(_) | Role::Calculated(_) => {
                    return Err(Failure::error(format!(
                        "{} is {} {}: it cannot be set",
                        v.name,
                        if v.causality == Causality::Output {
                            "an"
                        } else {
                            "a"
                        },
                        v.causality.name()
                    )));
                }
            };
            check_value(v, &value).map_err(Failure::error)?;
            targets.push((v, index, value));
        }
        for (v, index, value) in targets {
            if self.values[index] != value {
                if matches!(v.role, Role::Parameter(_)) {
                    // Only possible before the end of initialisation: the net changes.
                    self.built = None;
                }
                self.values[index] = value;
            }
        }
        Ok(fmi2Status::fmi2OK)
    }
}
