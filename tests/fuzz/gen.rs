//! Random arguments for the FMI fuzzer: value references, values (sane ones that keep nets
//! small and solves short, and nasty ones: NaN, infinities, huge, tiny, negative), step sizes,
//! strings, and corruptions of serialised FMU states.
//!
//! Variables are taken by name and causality from the generated table of
//! `modelDescription.xml`, so new variables are fuzzed too (with values around their start).

use codend::fmi::variables::{by_name, Causality, Kind, Variable, VARIABLES};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::Rng;
use std::ffi::CString;

/// Integer parameters that decide how long one call may run: the net size (knots) and the
/// solver's work per step (iterations × 2^(depth+1) solves). The fuzzer gives them only small
/// values or values the FMU refuses, and keeps them out of byte corruptions.
pub const COSTLY: [&str; 4] = [
    "net.meshesAround",
    "net.meshesAlong",
    "solver.maxIterations",
    "solver.maxContinuationDepth",
];

pub fn variables(kind: Kind) -> Vec<&'static Variable> {
    VARIABLES.iter().filter(|v| v.kind == kind).collect()
}

/// A value reference: mostly one of `kind`, sometimes of another type or unknown.
pub fn value_reference(rng: &mut StdRng, kind: Kind) -> u32 {
    match rng.gen_range(0..20) {
        0 => *[u32::MAX, 0, 99, 199, 299, 399, 100_000]
            .choose(rng)
            .expect("non-empty"),
        1 => rng.gen(),
        2 => VARIABLES.choose(rng).expect("variables").value_reference,
        _ => {
            let of_kind = variables(kind);
            match of_kind.choose(rng) {
                Some(v) => v.value_reference,
                None => rng.gen(),
            }
        }
    }
}

pub fn nasty_real(rng: &mut StdRng) -> f64 {
    *[
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        1e300,
        -1e300,
        1e-300,
        -1e-300,
        5e-324,
        f64::MIN_POSITIVE,
        0.0,
        -0.0,
        -1.0,
        1e15,
        -1e15,
    ]
    .choose(rng)
    .expect("non-empty")
}

/// A value a master might really set: keeps nets at most 24 × 10 meshes and solves short.
pub fn sane_real(rng: &mut StdRng, v: &Variable) -> f64 {
    match v.name {
        "net.meshSide" => rng.gen_range(0.05..0.4),
        "twine.k1" => 10f64.powf(rng.gen_range(1.0..6.0)),
        "twine.k2" => *[0.0, -7884.0, rng.gen_range(-1e4..1e4)]
            .choose(rng)
            .unwrap(),
        "twine.k3" => *[0.0, 86618.0, rng.gen_range(0.0..1e5)].choose(rng).unwrap(),
        "solver.tolerance" => 10f64.powf(rng.gen_range(-9.0..-2.0)),
        "flow.x" => *[1.0, 0.0, -1.0, rng.gen_range(-1.0..3.0)]
            .choose(rng)
            .unwrap(),
        "flow.y" | "flow.z" => *[0.0, 0.0, rng.gen_range(-1.0..1.0)].choose(rng).unwrap(),
        "opening.a" | "opening.b" => rng.gen_range(0.05..1.8),
        _ => {
            let start = match v.start {
                Some(codend::fmi::variables::Start::Real(x)) => x,
                _ => 1.0,
            };
            let x = if start == 0.0 {
                rng.gen_range(0.0..1.0)
            } else {
                start * rng.gen_range(0.5..2.0)
            };
            x.max(v.min.unwrap_or(f64::NEG_INFINITY))
                .min(v.max.unwrap_or(f64::INFINITY))
        }
    }
}

pub fn real(rng: &mut StdRng, vr: u32) -> f64 {
    let v = codend::fmi::variables::by_value_reference(vr);
    match (v, rng.gen_range(0..10)) {
        (Some(v), 0..=6) if v.kind == Kind::Real => sane_real(rng, v),
        (_, 7) => rng.gen_range(-10.0..10.0),
        _ => nasty_real(rng),
    }
}

pub fn sane_integer(rng: &mut StdRng, v: &Variable) -> i32 {
    match v.name {
        "net.meshesAround" => rng.gen_range(3..=24),
        "net.meshesAlong" => rng.gen_range(1..=10),
        "solver.maxIterations" => rng.gen_range(1..=60),
        "solver.maxContinuationDepth" => rng.gen_range(0..=2),
        _ => {
            let lo = v.min.unwrap_or(-3.0).max(-1000.0) as i32;
            let hi = v.max.unwrap_or(1000.0).min(1000.0) as i32;
            rng.gen_range(lo..=hi.max(lo))
        }
    }
}

/// Integers the FMU must refuse, or anything for variables whose size costs nothing.
pub fn nasty_integer(rng: &mut StdRng, v: Option<&Variable>) -> i32 {
    match v {
        Some(v) if COSTLY.contains(&v.name) => {
            // Below the minimum or above the maximum of the XML: refused by the setter.
            let below = v.min.map_or(i32::MIN, |m| m as i32 - 1);
            let above = v.max.map_or(below, |m| m as i32 + 1);
            *[below, above, i32::MIN, -1].choose(rng).unwrap()
        }
        _ => *[i32::MIN, i32::MAX, -1, 0, 1, 2, 4, 100_001]
            .choose(rng)
            .unwrap(),
    }
}

pub fn integer(rng: &mut StdRng, vr: u32) -> i32 {
    let v = codend::fmi::variables::by_value_reference(vr);
    match (v, rng.gen_range(0..10)) {
        (Some(v), 0..=6) if v.kind == Kind::Integer => sane_integer(rng, v),
        (v, _) => nasty_integer(rng, v),
    }
}

pub fn boolean(rng: &mut StdRng) -> i32 {
    *[0, 1, 1, 2, -1, i32::MAX].choose(rng).unwrap()
}

/// Strings for fmi2SetString: the net file or garbage. `example` is an absolute path to a
/// valid small net file.
pub fn string(rng: &mut StdRng, example: &str) -> Option<CString> {
    Some(match rng.gen_range(0..12) {
        0..=3 => CString::new("").unwrap(),
        4 => CString::new(example).unwrap(),
        5 => CString::new("missing.json").unwrap(),
        6 => CString::new("/nonexistent/dir/net.json").unwrap(),
        7 => CString::new("100%s%n%d.json").unwrap(),
        8 => CString::new(vec![0xff, 0xfe, b'x']).unwrap(), // not UTF-8
        9 => CString::new("x".repeat(5000)).unwrap(),
        10 => CString::new("/").unwrap(),
        _ => return None, // a NULL pointer in the array
    })
}

/// Communication step sizes: mostly fine, sometimes refused or extreme.
pub fn step_size(rng: &mut StdRng) -> f64 {
    match rng.gen_range(0..10) {
        0..=6 => *[0.1, 1.0, 0.01, 0.25].choose(rng).unwrap(),
        7 => rng.gen_range(1e-6..10.0),
        _ => nasty_real(rng),
    }
}

pub fn status_kind(rng: &mut StdRng) -> i32 {
    *[0, 1, 2, 2, 2, 3, 3, 4, -1, 77, i32::MIN]
        .choose(rng)
        .unwrap()
}

pub fn log_category(rng: &mut StdRng) -> CString {
    let names = [
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusError",
        "logStatusFatal",
        "logNonlinearSystems",
        "logSingularLinearSystems",
        "logAll",
        "logEverything",
        "",
        "%s%n",
    ];
    CString::new(*names.choose(rng).unwrap()).unwrap()
}

/// The byte ranges of the integer data of the COSTLY parameters in a serialised state, by the
/// layout documented in src/fmi/state.rs (magic, length, GUID, machine, times, then per value
/// a tag byte and its data). None when the bytes do not parse that way.
fn costly_ranges(bytes: &[u8]) -> Option<Vec<std::ops::Range<usize>>> {
    let u32_at = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let mut at = 16;
    at += 4 + u32_at(at)?; // GUID
    at += 4 + 8 + 8; // machine, time, start time
    let count = u32_at(at)?;
    at += 4;
    if count != VARIABLES.len() {
        return None;
    }
    let mut ranges = Vec::new();
    for v in VARIABLES.iter() {
        let tag = *bytes.get(at)?;
        at += 1;
        let len = match tag {
            0 => 0,
            1 => 8,
            2 => 4,
            3 => 1,
            4 => 4 + u32_at(at)?,
            _ => return None,
        };
        if COSTLY.contains(&v.name) {
            ranges.push(at..at + len);
        }
        at += len;
    }
    (ranges.len() == COSTLY.len()).then_some(ranges)
}

/// A corrupted copy of a serialised state, and what was done (for the trace). Never touches
/// the COSTLY integers (a flipped high byte of net.meshesAlong would ask for a million-knot
/// net, legitimately, and eat the time budget).
pub fn corrupt(rng: &mut StdRng, bytes: &[u8]) -> (Vec<u8>, String) {
    let mut out = bytes.to_vec();
    let forbidden = costly_ranges(bytes);
    let safe = |i: usize| {
        forbidden
            .as_ref()
            .is_some_and(|r| !r.iter().any(|r| r.contains(&i)))
    };
    match rng.gen_range(0..8) {
        0 if !out.is_empty() => {
            let n = rng.gen_range(0..out.len());
            out.truncate(n);
            (out, format!("truncated to {n}"))
        }
        1 => {
            let extra = rng.gen_range(1..64);
            out.extend((0..extra).map(|_| rng.gen::<u8>()));
            (out, format!("{extra} random bytes appended"))
        }
        2 => {
            let n = rng.gen_range(0..64);
            (
                (0..n).map(|_| rng.gen()).collect(),
                format!("{n} random bytes"),
            )
        }
        3 if out.len() > 8 => {
            // A plausible total length field that lies.
            let lie = rng.gen::<u64>() >> rng.gen_range(0..64);
            out[8..16].copy_from_slice(&lie.to_le_bytes());
            (out, format!("length field {lie}"))
        }
        4 if out.len() > 24 => {
            // A NaN, infinity or huge value over 8 bytes of the tail (node positions).
            let at = rng.gen_range(out.len() * 2 / 3..out.len() - 8);
            let x = nasty_real(rng);
            out[at..at + 8].copy_from_slice(&x.to_le_bytes());
            (out, format!("f64 {x:e} at byte {at}"))
        }
        _ if forbidden.is_some() => {
            let flips = rng.gen_range(1..4);
            let mut done = Vec::new();
            for _ in 0..flips {
                let at = rng.gen_range(0..out.len());
                if safe(at) {
                    let bit = rng.gen_range(0..8);
                    out[at] ^= 1 << bit;
                    done.push(format!("{at}.{bit}"));
                }
            }
            (out, format!("bits flipped at {}", done.join(",")))
        }
        _ => {
            // The layout did not parse: change the magic only.
            if let Some(b) = out.first_mut() {
                *b ^= 0x20;
            }
            (out, "magic changed".into())
        }
    }
}

/// The Real outputs and calculated parameters: what must be finite after an fmi2OK get.
pub fn is_computed_real(vr: u32) -> bool {
    codend::fmi::variables::by_value_reference(vr).is_some_and(|v| {
        v.kind == Kind::Real
            && matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            )
    })
}

pub fn vr(name: &str) -> u32 {
    by_name(name)
        .unwrap_or_else(|| panic!("{name} is not a variable"))
        .value_reference
}
