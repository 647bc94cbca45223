//! Fuzzer operations on FMU states: get (new or overwriting), set (own, foreign, freed,
//! NULL), free, serialise (exact, short or NULL buffers) and deserialise (intact or corrupted
//! bytes). A state restored from intact bytes must give back its outputs bit for bit.

use super::gen;
use super::master::Saved;
use super::master::F;
use super::ops::call;
use crate::Fuzzer;
use codend::fmi::types::*;
use codend::fmi::*;
use rand::seq::SliceRandom;
use rand::Rng;
use std::ptr::null_mut;

use fmi2Status::*;

pub fn garbage_handle(f: &mut Fuzzer) -> fmi2FMUstate {
    (*[0x10usize, 0x1000, usize::MAX & !7, 0xdead_bee8]
        .choose(&mut f.rng)
        .unwrap()) as fmi2FMUstate
}

pub fn get_state(f: &mut Fuzzer, i: usize) -> Result<(), String> {
    let outputs = f.outputs(i)?;
    let existing = f.insts[i].states.choose(&mut f.rng).copied();
    let variant = f.rng.gen_range(0..20);
    let mut h: fmi2FMUstate = match (variant, existing) {
        (0, _) => garbage_handle(f),
        (1..=3, Some(s)) => s.handle,
        _ => null_mut(),
    };
    let given = h;
    let out_ptr: *mut fmi2FMUstate = if variant == 4 { null_mut() } else { &mut h };
    f.note(format!(
        "#{} fmi2GetFMUstate({given:?}, variant {variant})",
        f.insts[i].id
    ));
    let s = call(f, i, F::States, "fmi2GetFMUstate", |c| unsafe {
        fmi2GetFMUstate(c, out_ptr)
    })?;
    let ours = given.is_null() || f.insts[i].state(given).is_some();
    if s == fmi2OK {
        if !ours || variant == 4 {
            return Err("fmi2GetFMUstate took a bad handle".into());
        }
        let machine = f.insts[i].machine;
        let saved = Saved {
            handle: h,
            machine,
            intact: true,
        };
        f.insts[i].states.retain(|s| s.handle != h);
        f.insts[i].states.push(saved);
        f.saved_outputs.retain(|(x, _)| *x != h);
        if let Some(o) = outputs {
            f.saved_outputs.push((h, o));
        }
    } else if ours && variant != 4 {
        return Err(format!("fmi2GetFMUstate refused a valid call: {s:?}"));
    }
    Ok(())
}

pub fn set_state(f: &mut Fuzzer, i: usize) -> Result<(), String> {
    let own = f.insts[i].states.choose(&mut f.rng).copied();
    let other = f
        .insts
        .iter()
        .filter(|x| x.id != f.insts[i].id)
        .flat_map(|x| x.states.iter().copied())
        .collect::<Vec<_>>();
    let variant = f.rng.gen_range(0..20);
    let (h, known) = match (variant, own) {
        (0, _) => (null_mut(), None),
        (1, _) => (garbage_handle(f), None),
        (2, _) if !other.is_empty() => (other.choose(&mut f.rng).unwrap().handle, None),
        (_, Some(s)) => (s.handle, Some(s)),
        _ => (null_mut(), None),
    };
    f.note(format!(
        "#{} fmi2SetFMUstate({h:?}, known {known:?})",
        f.insts[i].id
    ));
    let s = call(f, i, F::States, "fmi2SetFMUstate", |c| unsafe {
        fmi2SetFMUstate(c, h)
    })?;
    match known {
        None if s != fmi2Error => return Err(format!("a foreign state gave {s:?}")),
        Some(k) if k.intact && s != fmi2OK => {
            return Err(format!("an intact state was refused: {s:?}"))
        }
        _ => {}
    }
    if s == fmi2OK {
        let k = known.expect("checked above");
        f.insts[i].machine = if k.intact { k.machine } else { None };
        let expected = f
            .saved_outputs
            .iter()
            .find(|(x, _)| *x == h)
            .map(|(_, o)| o.clone());
        if let (true, Some(expected)) = (k.intact, expected) {
            let now = f.outputs(i)?;
            if now.as_ref() != Some(&expected) {
                return Err(format!(
                    "restored outputs {now:?} differ from the saved {expected:?}"
                ));
            }
            f.stats.restores_checked += 1;
        }
    }
    Ok(())
}

pub fn free_state(f: &mut Fuzzer, i: usize) -> Result<(), String> {
    let own = f.insts[i].states.choose(&mut f.rng).copied();
    let variant = f.rng.gen_range(0..10);
    let mut h = match (variant, own) {
        (0, _) => garbage_handle(f),
        (1, _) | (_, None) => null_mut(),
        (_, Some(s)) => s.handle,
    };
    let given = h;
    let p: *mut fmi2FMUstate = if variant == 2 { null_mut() } else { &mut h };
    f.note(format!(
        "#{} fmi2FreeFMUstate({given:?}, variant {variant})",
        f.insts[i].id
    ));
    let s = call(f, i, F::States, "fmi2FreeFMUstate", |c| unsafe {
        fmi2FreeFMUstate(c, p)
    })?;
    let valid = variant != 2 && (given.is_null() || f.insts[i].state(given).is_some());
    if valid != (s == fmi2OK) {
        return Err(format!(
            "fmi2FreeFMUstate({given:?}, variant {variant}) gave {s:?}"
        ));
    }
    if s == fmi2OK {
        if !h.is_null() {
            return Err("fmi2FreeFMUstate did not NULL the handle".into());
        }
        f.insts[i].states.retain(|s| s.handle != given);
        f.saved_outputs.retain(|(x, _)| *x != given);
    }
    Ok(())
}

pub fn serialise(f: &mut Fuzzer, i: usize) -> Result<(), String> {
    let Some(state) = f.insts[i].states.choose(&mut f.rng).copied() else {
        return Ok(());
    };
    let h = if f.rng.gen_ratio(1, 10) {
        garbage_handle(f)
    } else {
        state.handle
    };
    let mut size = 0usize;
    f.note(format!(
        "#{} fmi2SerializedFMUstateSize({h:?})",
        f.insts[i].id
    ));
    let s = call(f, i, F::States, "fmi2SerializedFMUstateSize", |c| unsafe {
        fmi2SerializedFMUstateSize(c, h, &mut size)
    })?;
    if (s == fmi2OK) != (h == state.handle) {
        return Err(format!("fmi2SerializedFMUstateSize({h:?}) gave {s:?}"));
    }
    if s != fmi2OK {
        return Ok(());
    }
    let variant = f.rng.gen_range(0..10);
    let mut bytes = vec![0 as fmi2Byte; size];
    let (p, n) = match variant {
        0 => (bytes.as_mut_ptr(), size - 1),
        1 => (null_mut(), size),
        _ => (bytes.as_mut_ptr(), size),
    };
    f.note(format!(
        "#{} fmi2SerializeFMUstate({h:?}, {n} bytes, variant {variant})",
        f.insts[i].id
    ));
    let s = call(f, i, F::States, "fmi2SerializeFMUstate", |c| unsafe {
        fmi2SerializeFMUstate(c, h, p, n)
    })?;
    if (s == fmi2OK) != (variant > 1) {
        return Err(format!(
            "fmi2SerializeFMUstate variant {variant} gave {s:?}"
        ));
    }
    if s == fmi2OK {
        let outputs = f
            .saved_outputs
            .iter()
            .find(|(x, _)| *x == h)
            .map(|(_, o)| o.clone());
        let bytes: Vec<u8> = bytes.into_iter().map(|b| b as u8).collect();
        let machine = if state.intact { state.machine } else { None };
        if f.blobs.len() >= 8 {
            let k = f.rng.gen_range(0..f.blobs.len());
            f.blobs.swap_remove(k);
        }
        f.blobs
            .push((bytes, machine, outputs.filter(|_| state.intact)));
    }
    Ok(())
}

pub fn deserialise(f: &mut Fuzzer, i: usize) -> Result<(), String> {
    let Some((blob, machine, outputs)) = f.blobs.choose(&mut f.rng).cloned() else {
        return Ok(());
    };
    let (bytes, what) = if f.rng.gen_bool(0.5) {
        (blob, "intact".to_string())
    } else {
        gen::corrupt(&mut f.rng, &blob)
    };
    let intact = what == "intact";
    let existing = f.insts[i].states.choose(&mut f.rng).copied();
    let variant = f.rng.gen_range(0..20);
    let mut h = match (variant, existing) {
        (0, _) => garbage_handle(f),
        (1 | 2, Some(s)) => s.handle,
        _ => null_mut(),
    };
    let given = h;
    f.note(format!(
        "#{} fmi2DeSerializeFMUstate({} bytes {what}, into {given:?})",
        f.insts[i].id,
        bytes.len()
    ));
    let s = call(f, i, F::States, "fmi2DeSerializeFMUstate", |c| unsafe {
        fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), bytes.len(), &mut h)
    })?;
    let ours = given.is_null() || f.insts[i].state(given).is_some();
    if intact && ours && s != fmi2OK {
        return Err(format!("intact bytes were refused: {s:?}"));
    }
    if s == fmi2OK {
        if !ours {
            return Err("fmi2DeSerializeFMUstate wrote into a foreign handle".into());
        }
        f.insts[i].states.retain(|s| s.handle != h);
        let m = if intact { machine } else { None };
        f.insts[i].states.push(Saved {
            handle: h,
            machine: m,
            intact,
        });
        f.saved_outputs.retain(|(x, _)| *x != h);
        if let (true, Some(o)) = (intact, outputs) {
            f.saved_outputs.push((h, o));
        }
    }
    Ok(())
}
