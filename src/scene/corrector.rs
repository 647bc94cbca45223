//! The warm step's corrector on the scene: the true residual `R(z) = ∇E_el(z) − f(x(z))` of
//! the net in displacements `z` from the predicted shape, its exact Jacobian
//! `J = H_el − ∂f/∂x` applied matrix-free (the slack-twine stiffness of `SlackStiffness` only
//! as a regularisation the corrector fades out, so the last iterations are exact Newton), and
//! a factorisation of it kept from step to step as the preconditioner of the Krylov solves
//! (`solver::Corrector`).
//!
//! Under dead loads `J` is the elastic Hessian itself (symmetric: CG, preconditioned by its
//! Cholesky factor); loads that follow the net (Morison drag, the catch) add the non-symmetric
//! `−∂f/∂x` (GMRES), preconditioned under Morison drag by the LU of `J` with the Morison
//! coupling assembled in (`jacobian_lu.rs`, on the Cholesky's own structure), and by the
//! elastic Hessian's Cholesky under the catch pressure (whose coupling the LU lacks), where
//! the LU does not fit in the memory limit or where it meets a zero pivot.

use super::budget::{analysis_error, limit_bytes};
use super::geometry::NetGeometry;
use super::jacobian_lu::JacobianAssembly;
use super::loads::{LoadJacobian, SceneLoads};
use super::twine_flips::TwineFlips;
use super::twine_kinks::TwineKinks;
use super::{Inputs, Scene, SceneError};
use crate::model::TotalEnergy;
use crate::solver::{
    BlockGmres, BlockOperator, Corrector, FactoredSystem, Precision, ShiftSchedule, SparseCholesky,
};
use nalgebra::Vector3;

/// What the memory messages call this workspace.
const WORKSPACE: &str = "the warm steps' workspace of the net";

/// Largest relative diagonal shift tried when the Hessian is not positive definite.
const MAX_SHIFT: f64 = 1e-2;

/// What the warm steps keep from one step to the next: the corrector's workspace and the
/// preconditioner factorisation.
pub(crate) struct WarmStep {
    pub corrector: Corrector,
    pub linear: LinearPart,
    /// The lockstep Krylov workspace of the sensitivities (`tangent.rs`), built at their
    /// first request.
    pub block: Option<BlockGmres>,
}

/// The Jacobian at the linearisation point and the kept factorisation.
pub(crate) struct LinearPart {
    factor: SparseCholesky,
    /// Exact elastic Hessian at the linearisation point (lower triangle, pattern order).
    hessian: Vec<f64>,
    /// Scratch: the values handed to the factorisation (Hessian plus any shift).
    factored: Vec<f64>,
    /// Relative diagonal shift of the kept factorisation (0: none).
    shift: f64,
    /// The scene epoch of the equilibrium the kept factorisation was formed at, if it was
    /// formed at one (by a tangent); `None` for one formed at a corrector iterate.
    pub equilibrium: Option<u64>,
    /// The Jacobian under loads that follow the net, assembled for its LU (built at the
    /// first such factorisation).
    jacobian: Option<JacobianAssembly>,
    /// Whether an LU of the Jacobian may be formed under loads that follow the net (its
    /// storage fits in the memory limit: [`Scene::allow_lu`]); else the elastic Hessian's
    /// Cholesky factor preconditions.
    lu_allowed: bool,
    /// The kept factorisation's correction for the twines flipped since it was formed.
    flips: TwineFlips,
    /// The Newton model's twines that the step stretches past their rest length, on their
    /// taut side.
    kinks: TwineKinks,
}

impl WarmStep {
    /// Builds the workspace (symbolic analysis of the Hessian pattern, ~15 ms on the paper
    /// net); its Cholesky factor may take `allowed` bytes (the memory limit is `limit` bytes)
    /// and is kept in `precision`.
    pub fn new(
        energy: &TotalEnergy,
        allowed: usize,
        limit: u64,
        precision: Precision,
    ) -> Result<Self, SceneError> {
        let p = energy.pattern();
        let mut factor =
            SparseCholesky::with_blocks_within(p.dim, &p.col_ptr, &p.row_idx, 3, allowed)
                .map_err(|e| analysis_error(WORKSPACE, e, limit))?;
        // The storage the analysis checked against `allowed` is the double-precision one.
        if precision == Precision::Single {
            factor.set_precision(Precision::Single);
        }
        Ok(WarmStep {
            corrector: Corrector::new(p.dim),
            linear: LinearPart {
                factor,
                hessian: vec![0.0; p.row_idx.len()],
                factored: vec![0.0; p.row_idx.len()],
                shift: 0.0,
                equilibrium: None,
                jacobian: None,
                lu_allowed: false,
                flips: TwineFlips::new(p.dim),
                kinks: TwineKinks::new(p.dim),
            },
            block: None,
        })
    }

    /// Bytes of its factor (see `SparseCholesky::bytes`, with any LU's) and of the Jacobian's
    /// assembly for it.
    pub fn factor_bytes(&self) -> usize {
        let assembly = self
            .linear
            .jacobian
            .as_ref()
            .map_or(0, JacobianAssembly::bytes);
        self.linear.factor.bytes().saturating_add(assembly)
    }

    /// Drops the kept factorisation and the corrector's record of its age (the next step
    /// factorises afresh).
    pub fn forget_factorisation(&mut self) {
        self.corrector.forget();
        self.linear.factor.invalidate();
        self.linear.flips.forget();
        self.linear.shift = 0.0;
        self.linear.equilibrium = None;
    }
}

/// The scene's equilibrium system for one target, borrowed from the scene.
pub(crate) struct Equilibrium<'a> {
    pub energy: &'a mut TotalEnergy,
    pub loads: &'a mut SceneLoads,
    pub geometry: &'a NetGeometry,
    pub inputs: &'a Inputs,
    pub linear: &'a mut LinearPart,
    /// Whether the loads follow the net (else they are set in `energy` once).
    pub follows: bool,
    pub positions: Vec<Vector3<f64>>,
    pub node_loads: Vec<Vector3<f64>>,
    /// The load Jacobian at the linearisation point.
    pub load_jacobian: LoadJacobian,
    pub load_evaluations: usize,
    pub error: Option<SceneError>,
}

impl<'a> Equilibrium<'a> {
    pub fn new(
        energy: &'a mut TotalEnergy,
        loads: &'a mut SceneLoads,
        geometry: &'a NetGeometry,
        inputs: &'a Inputs,
        linear: &'a mut LinearPart,
    ) -> Self {
        let n = geometry.net().nodes.len();
        let follows = loads.follow_the_net(inputs);
        Equilibrium {
            energy,
            loads,
            geometry,
            inputs,
            linear,
            follows,
            positions: Vec::with_capacity(n),
            node_loads: vec![Vector3::zeros(); n],
            load_jacobian: LoadJacobian::new(n),
            load_evaluations: 0,
            error: None,
        }
    }

    /// [`FactoredSystem::refactorise`] in double precision (a storage of its own beside the
    /// warm steps' single-precision factor, allocated the first time: the caller counts
    /// [`LinearPart::exact_bytes_to_allocate`] in its memory check): the tangents' factor of
    /// the equilibrium, with which their Krylov solves converge to 1e-12 in one or two
    /// products a column instead of five or six.
    pub fn refactorise_exact(&mut self) -> Result<(), String> {
        self.linear.factor.set_exact(true);
        let result = self.refactorise();
        self.linear.factor.set_exact(false);
        result
    }
}

impl Equilibrium<'_> {
    /// The elastic Hessian at the linearisation point (lower triangle, pattern order).
    #[cfg(test)]
    pub fn hessian(&self) -> &[f64] {
        &self.linear.hessian
    }
}

impl LinearPart {
    /// Bytes [`Equilibrium::refactorise_exact`] allocates the first time (0 after).
    pub fn exact_bytes_to_allocate(&self) -> usize {
        self.factor.exact_bytes_to_allocate()
    }

    /// Bytes the first LU of the Jacobian of a net of `twines` twines allocates, `exact`
    /// (double precision) or in the factor's precision: the upper factor and the assembly.
    fn lu_bytes_to_allocate(&self, exact: bool, twines: usize) -> usize {
        let assembly = match self.jacobian {
            None => JacobianAssembly::bytes_for(twines, self.hessian.len()),
            Some(_) => 0,
        };
        self.factor
            .lu_bytes_to_allocate(exact)
            .saturating_add(assembly)
    }
}

impl FactoredSystem for Equilibrium<'_> {
    fn dim(&self) -> usize {
        self.energy.dim()
    }

    fn residual(&mut self, z: &[f64], r: &mut [f64]) -> Option<f64> {
        if self.follows {
            self.energy.positions(z, &mut self.positions);
            self.load_evaluations += 1;
            if let Err(e) = self.loads.at(
                self.geometry,
                &self.positions,
                self.inputs,
                &mut self.node_loads,
            ) {
                self.error = Some(e);
                r.iter_mut().for_each(|v| *v = f64::NAN);
                return None;
            }
            self.energy.set_loads(&self.node_loads);
            self.energy.value_gradient(z, r);
            return None;
        }
        // Dead loads: the total energy is the potential of the residual.
        Some(self.energy.value_gradient(z, r))
    }

    fn measure(&self, r: &[f64]) -> f64 {
        self.energy.nodal_force_measure(r)
    }

    fn symmetric(&self) -> bool {
        !self.follows
    }

    fn linearise(&mut self, z: &[f64], regularisation: f64) {
        let scale = self.energy.slack_scale();
        self.energy.set_slack_scale(regularisation);
        let l = &mut *self.linear;
        l.flips.linearise(self.energy, z, &mut l.hessian);
        l.kinks.clear();
        self.energy.set_slack_scale(scale);
        if self.follows {
            self.load_jacobian
                .linearise(self.energy, self.loads, self.geometry, self.inputs, z);
        }
    }

    fn jacobian_product(&mut self, v: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        self.energy
            .pattern()
            .add_symmetric_product(&self.linear.hessian, v, out);
        self.linear.kinks.add_product(v, out);
        if !self.follows {
            return;
        }
        if let Err(e) = self.load_jacobian.subtract_product(
            self.energy,
            self.loads,
            self.geometry,
            self.inputs,
            v,
            out,
        ) {
            self.error = Some(e);
        }
    }

    /// The twines the step stretches past their rest length put on their taut side
    /// (`twine_kinks.rs`), and the preconditioner's correction with them.
    fn refine_model(&mut self, z: &[f64], trial: &[f64], rhs: &mut [f64]) -> bool {
        let l = &mut *self.linear;
        let refined = l
            .kinks
            .refine(self.energy, z, trial, l.flips.linearised_states(), rhs);
        if refined {
            l.flips.correct(self.energy, z, l.kinks.taut());
        }
        refined
    }

    fn factorised(&self) -> bool {
        self.linear.factor.is_factorised()
    }

    fn refactorise(&mut self) -> Result<(), String> {
        // Under loads that follow the net, the LU of the whole Jacobian (unshifted: a pivot it
        // cannot take hands over to the elastic Hessian's shifted Cholesky below).
        if self.follows && self.linear.lu_allowed {
            let l = &mut *self.linear;
            if l.jacobian.is_none() {
                l.jacobian = JacobianAssembly::new(self.energy, self.geometry.net());
            }
            if let Some(jacobian) = &mut l.jacobian {
                jacobian.assemble(&l.hessian, self.load_jacobian.blocks());
                let ok = l
                    .factor
                    .factorise_lu(&jacobian.lower, &jacobian.upper)
                    .is_ok();
                if ok {
                    l.equilibrium = None;
                    l.flips.at_refactorise();
                    return Ok(());
                }
            }
        }
        let l = &mut *self.linear;
        l.equilibrium = None;
        l.factored.copy_from_slice(&l.hessian);
        // The shift that worked last, ten times smaller; none first when none was needed.
        let schedule = ShiftSchedule {
            start: if l.shift > 1e-12 { l.shift * 0.1 } else { 0.0 },
            first: 1e-12,
            growth: 100.0,
            largest: MAX_SHIFT,
            tries: usize::MAX,
        };
        match l
            .factor
            .factorise_shifted(&mut l.factored, &schedule)
            .result
        {
            Ok(shift) => {
                l.shift = shift;
                l.flips.at_refactorise();
                Ok(())
            }
            Err(_) => {
                l.flips.forget();
                Err("the elastic Hessian could not be factorised".into())
            }
        }
    }

    fn precondition(&mut self, v: &mut [f64]) {
        self.linear.factor.solve_in_place(v);
        self.linear.flips.apply(&mut self.linear.factor, v);
    }
}

/// The tangents' lockstep solves: the Jacobian column by column, the kept factor applied to
/// all columns in one pass.
impl BlockOperator for Equilibrium<'_> {
    fn apply(&mut self, v: &[f64], out: &mut [f64]) {
        self.jacobian_product(v, out)
    }

    fn precondition_columns(&mut self, v: &mut [f64], columns: usize) {
        self.linear.factor.solve_columns_in_place(v, columns);
    }
}

impl Scene {
    /// Lets the warm steps' workspace factorise the Jacobian by LU under `inputs` if their
    /// loads follow the net through Morison drag alone (no catch pressure) and the LU's
    /// storage (`exact`: in double precision) fits in the memory limit beside the rest;
    /// otherwise its factorisations stay the elastic Hessian's Cholesky (a slower
    /// preconditioner there, never a failure).
    pub(super) fn allow_lu(&mut self, inputs: &Inputs, exact: bool) {
        let applies = self.lu_applies(inputs);
        let Some(warm) = self.warm.as_ref() else {
            return;
        };
        let room = applies && {
            let twines = self.geometry.net().twines.len();
            let needed = warm.linear.lu_bytes_to_allocate(exact, twines) as u64;
            let limit = limit_bytes(self.settings.memory_limit_mb);
            self.memory
                .room_for(WORKSPACE, needed, limit, self.workspaces())
                .is_ok()
        };
        if let Some(warm) = self.warm.as_mut() {
            warm.linear.lu_allowed = room;
        }
    }

    /// Whether the Jacobian under `inputs` is one the LU assembles whole: loads that follow
    /// the net through Morison drag alone. Not under the catch pressure: its coupling of a
    /// mesh's knots is not in the LU, which then cut no Krylov products and cost twice the
    /// Cholesky (the towing bench's catch 0 → 10 meshes on the 50×26 net, two rounds: 42 → 43
    /// products a step, 14.9 / 14.6 → 21.8 / 29.3 ms).
    pub(super) fn lu_applies(&self, inputs: &Inputs) -> bool {
        self.loads.follow_the_net(inputs) && self.loads.catch_pressure(inputs) == 0.0
    }

    /// Builds the warm steps' workspace if it is not yet, within the memory limit, its kept
    /// factor in single precision: a preconditioner, where single precision halves a solve's
    /// memory traffic (~1.8× faster on the paper net) and its ~1e-4 relative error is one
    /// more Krylov iteration at most.
    pub(super) fn ensure_warm_step(&mut self) -> Result<(), SceneError> {
        self.ensure_warm_step_in(Precision::Single)
    }

    /// As [`Scene::ensure_warm_step`] with the kept factor in `precision` (the tangents'
    /// workspaces of the displacements a mirror reverses, which only ever solve at an
    /// equilibrium: double, so that their solves converge in a product or two).
    pub(super) fn ensure_warm_step_in(&mut self, precision: Precision) -> Result<(), SceneError> {
        if self.warm.is_none() {
            let limit = limit_bytes(self.settings.memory_limit_mb);
            let allowed = self.memory.warm_allowance(limit, self.workspaces());
            self.memory.room_for_factor(WORKSPACE, allowed, limit)?;
            self.warm = Some(WarmStep::new(&self.energy, allowed, limit, precision)?);
        }
        Ok(())
    }
}
