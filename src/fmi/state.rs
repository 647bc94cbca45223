//! FMU states (fmi2GetFMUstate / fmi2SetFMUstate) and their byte form
//! (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate).
//!
//! A state is everything an instance needs to go on: the state machine, the time, the parameter
//! and input values, the last step's report, and the scene's equilibrium (positions, inputs,
//! outputs) with the opening it was built at. Saving copies node positions only (no solver
//! workspace), so it is cheap enough to do before every step. Saving and restoring also make
//! the scene forget its solver history (`Scene::forget_solver_history`): the next solve then
//! depends on the state alone, and a restored run repeats the original one bit for bit, at the
//! price of one fresh factorisation in the step after a save.
//!
//! Byte layout (little-endian): magic, total length (u64), GUID (u32 length + bytes), machine
//! (u32), time, start time (f64), values (u32 count, then per value a tag byte and its data),
//! report, then the scene (u8 flag; opening a, b; node count u64; `SceneState::to_bytes` with
//! its u64 length). A state serialised by another build of the interface (another GUID) is
//! refused.

use super::boundary::Machine;
use super::instance::Value;
use super::variables::{GUID, VARIABLES};
use crate::scene::{SceneState, SolveReport};
use std::ffi::CString;

const MAGIC: &[u8; 8] = b"CodEndS\x02";

/// What the step outputs `solver.*` report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    pub iterations: usize,
    pub substeps: usize,
    pub converged: bool,
    /// Wall time of the solve, s.
    pub seconds: f64,
    /// Load re-evaluations (loads that follow the net).
    pub load_updates: usize,
}

impl From<SolveReport> for StepReport {
    fn from(r: SolveReport) -> Self {
        StepReport {
            iterations: r.iterations,
            substeps: r.substeps,
            converged: r.converged,
            seconds: r.seconds,
            load_updates: r.load_updates,
        }
    }
}

/// A scene's equilibrium and the opening it was built at.
#[derive(Clone, Debug)]
pub struct SavedScene {
    pub opening: (f64, f64),
    pub state: SceneState,
}

/// One saved FMU state.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub machine: Machine,
    pub time: f64,
    pub start_time: f64,
    pub values: Vec<Value>,
    pub report: StepReport,
    pub scene: Option<SavedScene>,
}

impl Snapshot {
    pub fn serialized_size(&self) -> usize {
        // Cheap relative to a solve; keeps one definition of the layout.
        self.to_bytes().len()
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&0u64.to_le_bytes()); // total length, filled in below
        put_bytes(&mut out, GUID.as_bytes());
        out.extend_from_slice(&self.machine.code().to_le_bytes());
        put_f64(&mut out, self.time);
        put_f64(&mut out, self.start_time);
        out.extend_from_slice(&(self.values.len() as u32).to_le_bytes());
        for v in &self.values {
            match v {
                Value::Computed => out.push(0),
                Value::Real(x) => {
                    out.push(1);
                    put_f64(&mut out, *x);
                }
                Value::Integer(i) => {
                    out.push(2);
                    out.extend_from_slice(&i.to_le_bytes());
                }
                Value::Boolean(b) => {
                    out.push(3);
                    out.push(u8::from(*b));
                }
                Value::String(s) => {
                    out.push(4);
                    put_bytes(&mut out, s.as_bytes());
                }
            }
        }
        let r = &self.report;
        out.extend_from_slice(&(r.iterations as u64).to_le_bytes());
        out.extend_from_slice(&(r.substeps as u64).to_le_bytes());
        out.push(u8::from(r.converged));
        put_f64(&mut out, r.seconds);
        out.extend_from_slice(&(r.load_updates as u64).to_le_bytes());
        match &self.scene {
            None => out.push(0),
            Some(s) => {
                out.push(1);
                put_f64(&mut out, s.opening.0);
                put_f64(&mut out, s.opening.1);
                out.extend_from_slice(&(s.state.positions.len() as u64).to_le_bytes());
                let bytes = s.state.to_bytes();
                out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
                out.extend_from_slice(&bytes);
            }
        }
        let total = out.len() as u64;
        out[8..16].copy_from_slice(&total.to_le_bytes());
        out
    }

    /// Parses bytes made by [`Snapshot::to_bytes`]; `bytes` may be longer than the state
    /// (masters may hand back the buffer they allocated).
    pub fn from_bytes(bytes: &[u8]) -> Result<Snapshot, String> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(8)? != MAGIC {
            return Err("not a serialized CodEnd FMU state".into());
        }
        let total = r.u64()? as usize;
        if total > bytes.len() {
            return Err(format!(
                "the state is {total} bytes but only {} were given",
                bytes.len()
            ));
        }
        r.bytes = &bytes[..total];
        let guid = r.sized()?;
        if guid != GUID.as_bytes() {
            return Err(format!(
                "the state was saved by an FMU with GUID {}; this one is {GUID}",
                String::from_utf8_lossy(guid)
            ));
        }
        let machine = Machine::from_code(r.u32()?).ok_or("bad state-machine code")?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        let count = r.u32()? as usize;
        if count != VARIABLES.len() {
            return Err(format!(
                "{count} values, but the FMU has {} variables",
                VARIABLES.len()
            ));
        }
        let mut values = Vec::with_capacity(count);
        for _ in 0..count {
            values.push(match r.u8()? {
                0 => Value::Computed,
                1 => Value::Real(r.f64()?),
                2 => Value::Integer(i32::from_le_bytes(r.array()?)),
                3 => Value::Boolean(r.u8()? != 0),
                4 => Value::String(
                    CString::new(r.sized()?).map_err(|_| "a string value holds a NUL")?,
                ),
                tag => return Err(format!("bad value tag {tag}")),
            });
        }
        for (v, value) in VARIABLES.iter().zip(&values) {
            let expected_computed = v.start.is_none();
            if expected_computed != matches!(value, Value::Computed) {
                return Err(format!("the value of {} does not fit the variable", v.name));
            }
        }
        let report = StepReport {
            iterations: r.u64()? as usize,
            substeps: r.u64()? as usize,
            converged: r.u8()? != 0,
            seconds: r.f64()?,
            load_updates: r.u64()? as usize,
        };
        let scene = match r.u8()? {
            0 => None,
            1 => {
                let opening = (r.f64()?, r.f64()?);
                let nodes = r.u64()? as usize;
                let len = r.u64()? as usize;
                let state =
                    SceneState::from_bytes(r.take(len)?, nodes).map_err(|e| e.to_string())?;
                Some(SavedScene { opening, state })
            }
            flag => return Err(format!("bad scene flag {flag}")),
        };
        if r.at != r.bytes.len() {
            return Err(format!("{} bytes left over", r.bytes.len() - r.at));
        }
        if !(time.is_finite() && start_time.is_finite() && report.seconds.is_finite()) {
            return Err("non-finite time".into());
        }
        Ok(Snapshot {
            machine,
            time,
            start_time,
            values,
            report,
            scene,
        })
    }
}

fn put_f64(out: &mut Vec<u8>, x: f64) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn put_bytes(out: &mut Vec<u8>, b: &[u8]) {
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b);
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| format!("truncated state at byte {}", self.at))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        Ok(self.take(N)?.try_into().expect("N bytes"))
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }

    fn sized(&mut self) -> Result<&'a [u8], String> {
        let n = self.u32()? as usize;
        self.take(n)
    }
}
