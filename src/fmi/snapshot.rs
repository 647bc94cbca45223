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
//! Byte layout (little-endian), format version 3: `CodEndS` and the version byte, total length
//! (u64), GUID (u32 length + bytes), machine (u32), time, start time (f64), values (u32 count,
//! then per value a tag byte and its data), report, the scene (u8 flag; opening a, b; node
//! count u64; `SceneState::to_bytes` with its u64 length), and last a checksum: the 64-bit
//! FNV-1a hash of every byte before it.
//!
//! Reading proves the bytes before it trusts them: the version, the length (nothing is read
//! past it, and nothing is allocated that the given bytes do not hold), the checksum (a byte
//! changed anywhere is refused), the GUID (a state of another build of the interface is
//! refused), then every field: codes, flags and counts in range, numbers finite, the sizes
//! consistent with each other. The instance then checks the values like setters do and the
//! scene against its net (`instance/snapshots.rs`, `Scene::restore`).

use super::machine::Machine;
use super::value::Value;
use super::variables::{GUID, VARIABLES};
use crate::scene::{SceneState, SolveReport};
use std::ffi::CString;

/// The first bytes of every serialised state, then the format version.
const MAGIC: &[u8; 7] = b"CodEndS";
const VERSION: u8 = 3;
/// Magic, version, total length and checksum: the smallest state.
const FRAME: usize = 8 + 8 + 8;

/// The 64-bit FNV-1a hash of `bytes` (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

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
        out.push(VERSION);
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
        let total = (out.len() + 8) as u64;
        out[8..16].copy_from_slice(&total.to_le_bytes());
        let checksum = fnv1a64(&out);
        out.extend_from_slice(&checksum.to_le_bytes());
        out
    }

    /// Parses bytes made by [`Snapshot::to_bytes`]; `bytes` may be longer than the state
    /// (masters may hand back the buffer they allocated).
    pub fn from_bytes(bytes: &[u8]) -> Result<Snapshot, String> {
        let mut r = Reader { bytes, at: 0 };
        if bytes.len() < FRAME || r.take(7)? != MAGIC {
            return Err(format!(
                "not a serialized CodEnd FMU state ({} bytes that do not start with {:?})",
                bytes.len(),
                String::from_utf8_lossy(MAGIC)
            ));
        }
        let version = r.u8()?;
        if version != VERSION {
            return Err(format!(
                "the state has format version {version}; this FMU reads version {VERSION} (it \
                 was saved by another build)"
            ));
        }
        let total = r.u64()?;
        if total < FRAME as u64 {
            return Err(format!(
                "the state's length field says {total} bytes, fewer than its {FRAME}-byte frame"
            ));
        }
        if total > bytes.len() as u64 {
            return Err(format!(
                "the state is {total} bytes but only {} were given",
                bytes.len()
            ));
        }
        let total = total as usize;
        let (body, stored) = bytes[..total].split_at(total - 8);
        let stored = u64::from_le_bytes(stored.try_into().expect("8 bytes"));
        let computed = fnv1a64(body);
        if stored != computed {
            return Err(format!(
                "checksum mismatch: the {total} bytes were changed after \
                 fmi2SerializeFMUstate (FNV-1a {computed:#018x}, the state says {stored:#018x})"
            ));
        }
        r.bytes = body;
        let guid = r.sized()?;
        if guid != GUID.as_bytes() {
            return Err(format!(
                "the state was saved by an FMU with GUID {}; this one is {GUID}",
                String::from_utf8_lossy(guid)
            ));
        }
        let code = r.u32()?;
        let machine =
            Machine::from_code(code).ok_or_else(|| format!("bad state-machine code {code}"))?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        if !(time.is_finite() && start_time.is_finite() && time >= start_time) {
            return Err(format!(
                "time {time} s and start time {start_time} s: both must be finite, the time not \
                 before the start"
            ));
        }
        let count = r.u32()? as usize;
        if count != VARIABLES.len() {
            return Err(format!(
                "{count} values, but the FMU has {} variables",
                VARIABLES.len()
            ));
        }
        let mut values = Vec::with_capacity(count);
        for v in &VARIABLES {
            values.push(match r.u8()? {
                0 => Value::Computed,
                1 => Value::Real(r.f64()?),
                2 => Value::Integer(i32::from_le_bytes(r.array()?)),
                3 => Value::Boolean(r.flag(v.name)?),
                4 => Value::String(
                    CString::new(r.sized()?)
                        .map_err(|_| format!("the value of {} holds a NUL", v.name))?,
                ),
                tag => return Err(format!("bad value tag {tag} for {}", v.name)),
            });
        }
        for (v, value) in VARIABLES.iter().zip(&values) {
            let expected_computed = v.start.is_none();
            if expected_computed != matches!(value, Value::Computed) {
                return Err(format!("the value of {} does not fit the variable", v.name));
            }
        }
        let report = StepReport {
            iterations: r.count("solver.iterations")?,
            substeps: r.count("solver.substeps")?,
            converged: r.flag("solver.converged")?,
            seconds: r.f64()?,
            load_updates: r.count("solver.loadUpdates")?,
        };
        if !(report.seconds.is_finite() && report.seconds >= 0.0) {
            return Err(format!(
                "solver.solveTime = {} s; it must be finite and >= 0",
                report.seconds
            ));
        }
        let scene = match r.u8()? {
            0 => None,
            1 => {
                let opening = (r.f64()?, r.f64()?);
                if ![opening.0, opening.1]
                    .iter()
                    .all(|x| x.is_finite() && *x > 0.0)
                {
                    return Err(format!(
                        "the scene's opening ({}, {}) m must be finite and > 0",
                        opening.0, opening.1
                    ));
                }
                let nodes = r.u64()?;
                let len = r.u64()?;
                // Each node takes 24 bytes of the given ones: a count the bytes cannot hold is
                // refused before anything is sized from it.
                let nodes = usize::try_from(nodes)
                    .ok()
                    .filter(|&n| n.checked_mul(24).is_some_and(|b| b <= body.len()))
                    .ok_or_else(|| {
                        format!("the scene's {nodes} nodes do not fit in {total} bytes")
                    })?;
                let len = usize::try_from(len).unwrap_or(usize::MAX);
                let state =
                    SceneState::from_bytes(r.take(len)?, nodes).map_err(|e| e.to_string())?;
                Some(SavedScene { opening, state })
            }
            flag => return Err(format!("bad scene flag {flag}")),
        };
        if r.at != r.bytes.len() {
            return Err(format!("{} bytes left over", r.bytes.len() - r.at));
        }
        // What the state machine implies: no scene before initialisation, one after it.
        match (machine, &scene) {
            (Machine::Instantiated, Some(_)) => {
                return Err("a state saved before initialisation holds a scene".into())
            }
            (Machine::StepComplete | Machine::StepFailed, None) => {
                return Err(format!("a state saved in {machine:?} holds no scene"))
            }
            _ => {}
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

    /// A byte that must be 0 or 1.
    fn flag(&mut self, what: &str) -> Result<bool, String> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("{what} = {b}; a flag must be 0 or 1")),
        }
    }

    /// A u64 count of a step's work, at most u32::MAX.
    fn count(&mut self, what: &str) -> Result<usize, String> {
        let n = self.u64()?;
        u32::try_from(n)
            .map(|n| n as usize)
            .map_err(|_| format!("{what} = {n} is out of range (at most {})", u32::MAX))
    }

    fn sized(&mut self) -> Result<&'a [u8], String> {
        let n = self.u32()? as usize;
        self.take(n)
    }
}
