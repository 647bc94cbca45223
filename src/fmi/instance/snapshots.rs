//! FMU states of an instance: snapshots kept in a registry, applied, (de)serialised.
//!
//! Restoring a state never solves: a state of the instance's own net is put into its scene
//! (`Scene::restore` checks it against the net); a state of other parameters gets a scene
//! built for them without the initial guess (`Scene::for_restore`), within the same memory
//! limit, and is refused when that net cannot be built. A refused state leaves the instance
//! untouched. The states held count against `solver.memoryLimit` with the scene.

use super::*;
use crate::scene::{limit_bytes, MemoryEstimate, NetSize};

const MB: f64 = (1u64 << 20) as f64;

impl Instance {
    // -----------------------------------------------------------------------------------
    // FMU states

    pub(super) fn snapshot(&self) -> Snapshot {
        Snapshot {
            machine: self.machine,
            time: self.time,
            start_time: self.start_time,
            values: self.values.clone(),
            report: self.report,
            scene: self.built.as_ref().map(|b| SavedScene {
                opening: b.opening,
                state: b.scene.state().clone(),
            }),
        }
    }

    pub(super) fn parameters_equal(&self, values: &[Value]) -> bool {
        Parameter::ALL
            .iter()
            .all(|p| self.values[p.index()] == values[p.index()])
    }

    /// Makes the instance what the snapshot describes. The scene is restored in place when
    /// it was built from the same parameters, else rebuilt (without a solve) and restored.
    pub(super) fn apply(&mut self, snapshot: &Snapshot) -> Result<(), String> {
        let reuse = self.parameters_equal(&snapshot.values)
            && matches!((&self.built, &snapshot.scene),
                (Some(b), Some(s)) if b.opening == s.opening);
        match &snapshot.scene {
            None => self.built = None,
            Some(saved) if reuse => {
                let built = self.built.as_mut().expect("checked");
                built
                    .scene
                    .restore(&saved.state)
                    .map_err(|e| format!("the state does not fit the scene: {e}"))?;
                // As after saving: the next solve starts without solver history, so the
                // restored run repeats the original one exactly.
                built.scene.forget_solver_history();
            }
            Some(saved) => {
                // Built from the state's own parameters (checked like setters when it was
                // deserialised); the instance's values stay until the scene exists.
                let previous = std::mem::replace(&mut self.values, snapshot.values.clone());
                let built = self.rebuild(saved);
                self.values = previous;
                self.built = Some(built?);
            }
        }
        self.values = snapshot.values.clone();
        self.machine = snapshot.machine;
        self.time = snapshot.time;
        self.start_time = snapshot.start_time;
        self.report = snapshot.report;
        Ok(())
    }

    /// A scene for the current parameters holding the saved equilibrium.
    pub(super) fn rebuild(&self, saved: &SavedScene) -> Result<Built, String> {
        let flow = saved.state.inputs.flow;
        let (config, base) =
            self.scene_config(saved.opening, flow, saved.state.inputs.blocked_meshes)?;
        let mut scene = Scene::for_restore(&config, base.as_deref())
            .map_err(|e| format!("the state's net cannot be built: {e}"))?;
        scene
            .restore(&saved.state)
            .map_err(|e| format!("the state does not fit its net: {e}"))?;
        Ok(Built {
            scene,
            opening: saved.opening,
        })
    }

    pub fn get_fmu_state(&mut self, handle: &mut fmi2FMUstate) -> Outcome {
        let snapshot = self.snapshot();
        if handle.is_null() {
            self.admit(&snapshot)?;
        }
        // The next solve must not depend on solver history a restore cannot bring back.
        if let Some(built) = &mut self.built {
            built.scene.forget_solver_history();
        }
        let key = *handle as usize;
        if !handle.is_null() {
            // The master hands back one of ours to be overwritten.
            let slot = self.snapshots.get_mut(&key).ok_or_else(|| {
                Failure::error("*FMUstate is neither NULL nor a state of this instance")
            })?;
            **slot = snapshot;
            return Ok(fmi2Status::fmi2OK);
        }
        *handle = self.keep(snapshot);
        Ok(fmi2Status::fmi2OK)
    }

    /// Bytes of the node positions the held states and `extra` more take.
    fn states_bytes(&self, extra: &Snapshot) -> u64 {
        let nodes = |s: &Snapshot| s.scene.as_ref().map_or(0, |s| s.state.positions.len());
        let held: usize = self.snapshots.values().map(|s| nodes(s)).sum();
        ((held + nodes(extra)) as u64).saturating_mul(24)
    }

    /// Refuses a new state that would take the instance (its scene's estimate and the states
    /// it holds) past `solver.memoryLimit`.
    fn admit(&self, snapshot: &Snapshot) -> Result<(), Failure> {
        let Some(built) = &self.built else {
            return Ok(());
        };
        let settings = built.scene.settings();
        let scene = built.scene.memory_in_use();
        let states = self.states_bytes(snapshot);
        if scene.saturating_add(states) > limit_bytes(settings.memory_limit_mb) {
            return Err(Failure::error(format!(
                "not enough memory for one more FMU state: with it the instance's {} states would \
                 take {:.1} MB beside its scene's {:.1} MB, more than solver.memoryLimit = {} MB; \
                 free states with fmi2FreeFMUstate",
                self.snapshots.len() + 1,
                states as f64 / MB,
                scene as f64 / MB,
                settings.memory_limit_mb
            )));
        }
        Ok(())
    }

    pub(super) fn keep(&mut self, snapshot: Snapshot) -> fmi2FMUstate {
        let boxed = Box::new(snapshot);
        let ptr = (&*boxed as *const Snapshot).cast_mut().cast();
        self.snapshots.insert(ptr as usize, boxed);
        ptr
    }

    pub(super) fn state(&self, handle: fmi2FMUstate) -> Result<&Snapshot, Failure> {
        self.snapshots
            .get(&(handle as usize))
            .map(|b| &**b)
            .ok_or_else(|| {
                Failure::error("FMUstate is not a state of this instance (freed, or NULL)")
            })
    }

    pub fn set_fmu_state(&mut self, handle: fmi2FMUstate) -> Outcome {
        // The scene is restored from a copy: the stored state may be set again later.
        let snapshot = self.state(handle)?.clone();
        self.apply(&snapshot).map_err(Failure::error)?;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn free_fmu_state(&mut self, handle: &mut fmi2FMUstate) -> Outcome {
        if handle.is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        self.snapshots
            .remove(&(*handle as usize))
            .ok_or_else(|| Failure::error("*FMUstate is not a state of this instance"))?;
        *handle = std::ptr::null_mut();
        Ok(fmi2Status::fmi2OK)
    }

    pub fn serialized_size(&self, handle: fmi2FMUstate) -> Result<usize, Failure> {
        Ok(self.state(handle)?.serialized_size())
    }

    pub fn serialize(&self, handle: fmi2FMUstate, out: &mut [fmi2Byte]) -> Outcome {
        let bytes = self.state(handle)?.to_bytes();
        if out.len() < bytes.len() {
            return Err(Failure::error(format!(
                "size = {} bytes, but the state needs {} (fmi2SerializedFMUstateSize)",
                out.len(),
                bytes.len()
            )));
        }
        for (o, b) in out.iter_mut().zip(&bytes) {
            *o = *b as fmi2Byte;
        }
        Ok(fmi2Status::fmi2OK)
    }

    pub fn deserialize(&mut self, bytes: &[u8], handle: &mut fmi2FMUstate) -> Outcome {
        let snapshot = Snapshot::from_bytes(bytes).map_err(Failure::error)?;
        for (v, value) in VARIABLES.iter().zip(&snapshot.values) {
            if value.kind().is_some() {
                check_value(v, value)
                    .map_err(|e| Failure::error(format!("the serialized state holds {e}")))?;
            }
        }
        check_net_size(&snapshot).map_err(|e| {
            Failure::error(format!(
                "the serialized state does not fit its parameters: {e}"
            ))
        })?;
        if handle.is_null() {
            self.admit(&snapshot)?;
            *handle = self.keep(snapshot);
        } else {
            let slot = self.snapshots.get_mut(&(*handle as usize)).ok_or_else(|| {
                Failure::error("*FMUstate is neither NULL nor a state of this instance")
            })?;
            **slot = snapshot;
        }
        Ok(fmi2Status::fmi2OK)
    }
}

/// The scene's node count against the net the state's own parameters make (a generated
/// cod-end: `2MN + 1` knots for diamond netting, `4MN + 1` T90, `MN + 1` square; a net file's count is checked against the file when restored),
/// and that net's memory estimate against the state's own `solver.memoryLimit`.
fn check_net_size(snapshot: &Snapshot) -> Result<(), String> {
    let Some(saved) = &snapshot.scene else {
        return Ok(());
    };
    let integer = |p: Parameter| match snapshot.values[p.index()] {
        Value::Integer(i) => usize::try_from(i).unwrap_or(0),
        _ => 0,
    };
    let generated = matches!(&snapshot.values[Parameter::NetFile.index()],
        Value::String(s) if s.as_bytes().is_empty());
    if !generated {
        return Ok(());
    }
    let spec = CodendSpec {
        meshes_around: integer(Parameter::NetMeshesAround),
        meshes_along: integer(Parameter::NetMeshesAlong),
        mesh_side: 1.0,
    };
    // The knot side does not change the counts.
    let mesh = match integer(Parameter::NetMeshType) {
        2 => MeshType::T90 { knot_side: 1.0 },
        3 => MeshType::Square,
        _ => MeshType::Diamond,
    };
    let bending = matches!(snapshot.values[Parameter::TwineOpeningStiffness.index()],
        Value::Real(k) if k > 0.0);
    let size = NetSize::of_codend(&spec, mesh, bending);
    let nodes = saved.state.positions.len() as u64;
    if nodes != size.nodes {
        return Err(format!(
            "it holds {nodes} knots, but net.meshesAround = {} and net.meshesAlong = {} make {} \
             ({} netting, net.meshType = {})",
            spec.meshes_around,
            spec.meshes_along,
            size.nodes,
            mesh.name(),
            mesh.code()
        ));
    }
    let method = match snapshot.values[Parameter::SolverMethod.index()] {
        Value::Integer(2) => Method::Cg,
        _ => Method::Newton,
    };
    MemoryEstimate::new(size, method, false)
        .check(integer(Parameter::SolverMemoryLimit))
        .map_err(|e| e.to_string())
}
