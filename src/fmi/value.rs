//! The value a parameter or input holds (or `Computed` for what is not stored), and the rules
//! a value must meet to be stored: the XML bounds and each variable's own.

use super::types::*;
use super::variables::*;
use std::ffi::CString;

/// A value of a parameter or input.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(CString),
    /// Outputs and calculated parameters: computed, not stored.
    Computed,
}

impl Value {
    pub(super) fn start(v: &Variable) -> Value {
        match v.start {
            Some(Start::Real(x)) => Value::Real(x),
            Some(Start::Integer(i)) => Value::Integer(i),
            Some(Start::Boolean(b)) => Value::Boolean(b),
            Some(Start::String(s)) => {
                Value::String(CString::new(s).expect("XML strings have no NUL"))
            }
            None => Value::Computed,
        }
    }

    pub(super) fn kind(&self) -> Option<Kind> {
        match self {
            Value::Real(_) => Some(Kind::Real),
            Value::Integer(_) => Some(Kind::Integer),
            Value::Boolean(_) => Some(Kind::Boolean),
            Value::String(_) => Some(Kind::String),
            Value::Computed => None,
        }
    }
}

/// An FMI scalar type of the getters and setters: its C type and its variable type.
pub trait Scalar {
    type C: Copy;
    const KIND: Kind;
    /// The C value of a stored or computed value of this type (`None` for another type).
    fn to_c(value: &Value) -> Option<Self::C>;
    fn from_c(c: Self::C) -> Value;
}

/// `fmi2Real`.
pub struct Real;
/// `fmi2Integer`.
pub struct Integer;
/// `fmi2Boolean` (an `int` in C: any non-zero value is true).
pub struct Boolean;

impl Scalar for Real {
    type C = fmi2Real;
    const KIND: Kind = Kind::Real;
    fn to_c(value: &Value) -> Option<fmi2Real> {
        match value {
            Value::Real(x) => Some(*x),
            _ => None,
        }
    }
    fn from_c(c: fmi2Real) -> Value {
        Value::Real(c)
    }
}

impl Scalar for Integer {
    type C = fmi2Integer;
    const KIND: Kind = Kind::Integer;
    fn to_c(value: &Value) -> Option<fmi2Integer> {
        match value {
            Value::Integer(i) => Some(*i),
            _ => None,
        }
    }
    fn from_c(c: fmi2Integer) -> Value {
        Value::Integer(c)
    }
}

impl Scalar for Boolean {
    type C = fmi2Boolean;
    const KIND: Kind = Kind::Boolean;
    fn to_c(value: &Value) -> Option<fmi2Boolean> {
        match value {
            Value::Boolean(b) => Some(if *b { fmi2True } else { fmi2False }),
            _ => None,
        }
    }
    fn from_c(c: fmi2Boolean) -> Value {
        Value::Boolean(c != 0)
    }
}

/// Whether a value may be stored in a variable: finite, within the XML bounds, and the rules
/// of each parameter and input (matched exhaustively: a new variable needs a rule).
pub fn check_value(v: &Variable, value: &Value) -> Result<(), String> {
    if value.kind() != Some(v.kind) {
        return Err(format!("a value of the wrong type for {}", v.name));
    }
    let number = match value {
        Value::Real(x) => {
            if !x.is_finite() {
                return Err(format!("{} = {x}: it must be finite", v.name));
            }
            Some(*x)
        }
        Value::Integer(i) => Some(f64::from(*i)),
        _ => None,
    };
    if let Some(x) = number {
        if let Some(min) = v.min {
            if x < min {
                return Err(format!("{} = {x}: it must be >= {min}", v.name));
            }
        }
        if let Some(max) = v.max {
            if x > max {
                return Err(format!("{} = {x}: it must be <= {max}", v.name));
            }
        }
    }
    let positive = || match number {
        Some(x) if x > 0.0 => Ok(()),
        _ => Err(format!(
            "{} = {}: it must be > 0",
            v.name,
            number.unwrap_or(f64::NAN)
        )),
    };
    match v.role {
        Role::Parameter(p) => {
            use Parameter as P;
            match p {
                P::NetMeshSide
                | P::LoadsReferenceSpeed
                | P::SolverTolerance
                | P::TwineK1
                | P::NetKnotSide => positive(),
                P::NetFile => match value {
                    Value::String(s) if s.to_str().is_err() => {
                        Err(format!("{} is not UTF-8", v.name))
                    }
                    _ => Ok(()),
                },
                P::NetMeshesAround
                | P::NetMeshesAlong
                | P::TwineK2
                | P::TwineK3
                | P::OpeningShape
                | P::LoadsModel
                | P::LoadsDragPerKnot
                | P::LoadsLiftPerKnot
                | P::TwineDiameter
                | P::WaterDensity
                | P::LoadsFrictionCoefficient
                | P::LoadsDragCoefficient
                | P::SolverMethod
                | P::SolverMaxIterations
                | P::SolverMaxContinuationDepth
                | P::LoadsNormalCoefficient
                | P::LoadsTangentialCoefficient
                | P::CatchPressureCoefficient
                | P::SolverMaxLoadUpdates
                | P::SolverRelativeTolerance
                | P::NetMeshType
                | P::TwineOpeningStiffness
                | P::ProfileStations
                | P::SolverMemoryLimit
                | P::SolverMaxSeconds => Ok(()),
            }
        }
        Role::Input(i) => match i {
            Input::FlowX | Input::FlowY | Input::FlowZ => Ok(()),
            Input::OpeningA | Input::OpeningB => positive(),
            // Range (<= net.meshesAlong) is the scene's check: it depends on the net.
            Input::CatchBlockedMeshes => Ok(()),
        },
        Role::Output(_) | Role::Calculated(_) => Err(format!("{} is computed, not set", v.name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_values_pass_their_own_checks() {
        for v in &VARIABLES {
            let value = Value::start(v);
            if value.kind().is_some() {
                check_value(v, &value).unwrap();
            }
        }
    }
}
