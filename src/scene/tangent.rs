//! The tangent of the equilibrium path: how the equilibrium moves when the inputs change, by
//! the implicit function theorem. At an equilibrium `R(x, p) = ∇E_el(x) − f(x, p) = 0` of the
//! free knots, with the fixed knots `X(p)` on the opening,
//!
//! `J dx = −(∂R/∂X dX/dp − ∂f/∂p) dp`,  `J = H_el − ∂f/∂x`,
//!
//! solved as `dx = lift + δ` with a smooth extension of the opening's motion as the lift.
//! where `∂R/∂X dX` is the elastic and load coupling of the free knots to the moving opening
//! (`H_el,fX − ∂f/∂X`), and `∂f/∂p` the direct change of the loads with the flow, the lift
//! directions (which follow the opening's shape) and the catch. One Krylov solve with the
//! warm steps' kept factorisation as preconditioner per direction (`Scene::tangent`), or one
//! lockstep solve for up to six directions (`Scene::tangents_at`, the sensitivities), each
//! pass over a factorisation of the equilibrium serving all of them; no finite differences.

use super::budget::limit_bytes;
use super::corrector::Equilibrium;
use super::{Inputs, Scene, SceneError};
use crate::model::Parity;
use crate::solver::{BlockGmres, FactoredSystem, Precision, MAX_COLUMNS};
use nalgebra::Vector3;

/// Relative accuracy (2-norm) of the tangent's linear solve, near double precision: outputs
/// read through the stiff twines (tension, stretch) multiply an error of `dx` by k1/l0.
pub(super) const TANGENT_RTOL: f64 = 1e-12;

/// Krylov products at most per tangent solve (per column of a block).
const TANGENT_PRODUCTS: usize = 200;

/// Krylov vectors per cycle of the block tangent solves (the warm steps' GMRES keeps 20):
/// with a factor of the equilibrium itself they converge in a handful of products under dead
/// loads, about a dozen under Morison drag. The workspace is `2·20 + 2` vectors of the
/// unknowns per column, checked against the memory limit when it is built.
const BLOCK_RESTART: usize = 20;

/// What the memory messages call the block solves' workspace.
const BLOCK_WORKSPACE: &str = "the sensitivities' Krylov workspace (the tangents at once)";

/// A tangent of the sensitivities: the motion `dx` of every node (m per unit of the change)
/// and the direct change of the loads `∂f/∂p dp` its right-hand side was built from (N per
/// node, fixed rows zero), which the outputs' change needs again.
#[derive(Clone, Debug)]
pub(super) struct Tangent {
    pub dx: Vec<Vector3<f64>>,
    pub direct_loads: Vec<Vector3<f64>>,
}

impl Tangent {
    /// The tangent of no change, on a net of `n` nodes.
    fn zero(n: usize) -> Self {
        Tangent {
            dx: vec![Vector3::zeros(); n],
            direct_loads: vec![Vector3::zeros(); n],
        }
    }

    /// Adds `other` (another part of the same change).
    fn add(&mut self, other: &Tangent) {
        for (a, b) in self.dx.iter_mut().zip(&other.dx) {
            *a += b;
        }
        for (a, b) in self.direct_loads.iter_mut().zip(&other.direct_loads) {
            *a += b;
        }
    }
}

impl Scene {
    /// `dx = (dx/dp) change`: the first-order motion of every node (m; fixed ones on the
    /// opening) at the current equilibrium when the inputs change by `change` (a difference of
    /// inputs: flow m/s, opening a and b m, blocked meshes). Needs a converged equilibrium.
    pub fn tangent(&mut self, change: &Inputs) -> Result<Vec<Vector3<f64>>, SceneError> {
        if !self.state.converged {
            return Err(SceneError::Config(
                "no equilibrium to differentiate: the scene holds an unsolved configuration".into(),
            ));
        }
        // On the symmetric half when the equilibrium keeps the mirror (a warm step's predictor
        // calls `tangent_to` in the mode its step chose, which this must not change).
        let (inputs, x) = (self.state.inputs, std::mem::take(&mut self.state.positions));
        self.choose_reduction(&inputs, &x);
        self.state.positions = x;
        self.tangent_to(change, TANGENT_RTOL)
    }

    /// As [`Scene::tangent`] with the linear solve's relative accuracy `rtol` (a predictor
    /// needs far less than a derivative).
    pub(super) fn tangent_to(
        &mut self,
        change: &Inputs,
        rtol: f64,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        let inputs = self.state.inputs;
        let positions = std::mem::take(&mut self.state.positions);
        let result = self.tangent_at(&positions, &inputs, change, rtol);
        self.state.positions = positions;
        result
    }

    /// The tangent at the equilibrium `x` of `inputs`, on the unknowns as the energy has them.
    /// On a folded energy a change with a flow across a mirror's plane is split
    /// ([`Scene::parity_parts`]): its symmetric part solved on the kept unknowns, its flow
    /// across each plane on the displacements that mirror reverses (the Jacobian keeps the
    /// parts apart at a symmetric equilibrium), each with its own factorisation of this
    /// equilibrium.
    fn tangent_at(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        change: &Inputs,
        rtol: f64,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        let parts = self.parity_parts(change);
        let mut dx = vec![Vector3::zeros(); x.len()];
        for (parity, part) in parts {
            let d = self.on_part(parity, |s| s.tangent_of_half(x, inputs, &part, rtol))?;
            for (a, b) in dx.iter_mut().zip(&d) {
                *a += b;
            }
        }
        Ok(dx)
    }

    /// The parts of `change` the unknowns as they are solve apart, each with its parity: the
    /// whole change unfolded; folded, what every mirror of the fold keeps (all but the flow
    /// across their planes; left out if it is no change and another part is not) and the flow
    /// across each mirror's plane, where it is not zero.
    fn parity_parts(&self, change: &Inputs) -> Vec<(Parity, Inputs)> {
        let mut kept = *change;
        let mut parts = Vec::with_capacity(3);
        for parity in [Parity::Odd, Parity::OddInY] {
            let axis = parity.reversed_axis().expect("an odd parity");
            if self.energy.is_folded_in(axis) && change.flow[axis] != 0.0 {
                kept.flow[axis] = 0.0;
                let mut across = Inputs::no_change();
                across.flow[axis] = change.flow[axis];
                parts.push((parity, across));
            }
        }
        if kept != Inputs::no_change() || parts.is_empty() {
            parts.insert(0, (Parity::Even, kept));
        }
        parts
    }

    /// Runs `solve` with the unknowns of `parity` and their own warm-step workspace in
    /// `self.warm` (the reversed parts' are kept apart: `warm_odd`, `warm_odd_y`), then puts
    /// the even part back.
    fn on_part<R>(
        &mut self,
        parity: Parity,
        solve: impl FnOnce(&mut Self) -> Result<R, SceneError>,
    ) -> Result<R, SceneError> {
        let swap = |s: &mut Self| match parity {
            Parity::Even => {}
            Parity::Odd => std::mem::swap(&mut s.warm, &mut s.warm_odd),
            Parity::OddInY => std::mem::swap(&mut s.warm, &mut s.warm_odd_y),
        };
        swap(self);
        self.energy.set_parity(parity);
        // The reversed parts' workspaces serve the tangents alone: their factors in double
        // precision (formed at an equilibrium, one or two Krylov products a column).
        let result = match parity {
            Parity::Even => Ok(()),
            Parity::Odd | Parity::OddInY => self.ensure_warm_step_in(Precision::Double),
        }
        .and_then(|()| solve(self));
        self.energy.set_parity(Parity::Even);
        swap(self);
        result
    }

    /// The tangent for `change` on the unknowns as the energy has them (the whole net, or one
    /// half of a symmetric one), with the warm steps' workspace in `self.warm`.
    fn tangent_of_half(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        change: &Inputs,
        rtol: f64,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        let (lift, b, _) = self.tangent_rhs(x, inputs, change)?;
        self.ensure_warm_step()?;
        self.allow_lu(inputs, false);
        let warm = self.warm.as_mut().expect("built above");
        // Preconditioned by a factorisation of this equilibrium itself (formed now unless the
        // kept one is): the tangent is then a function of the equilibrium alone, the same
        // bit for bit after a state is restored, whatever steps came before.
        let epoch = self.epoch;
        if warm.linear.equilibrium != Some(epoch) {
            // Not even the shift of earlier factorisations carries over.
            warm.forget_factorisation();
        }
        self.energy.set_reference(x);
        let dim = self.energy.dim();
        let mut rhs = vec![0.0; dim];
        self.energy.gather(&b, 1.0, &mut rhs);
        let mut dz = vec![0.0; dim];
        let zero = vec![0.0; dim];
        let mut system = Equilibrium::new(
            &mut self.energy,
            &mut self.loads,
            &self.geometry,
            inputs,
            &mut warm.linear,
        );
        let solved =
            warm.corrector
                .solve_linear(&mut system, &zero, &rhs, &mut dz, rtol, TANGENT_PRODUCTS);
        if let Some(e) = system.error.take() {
            return Err(e);
        }
        if let Ok((_, _, factorisations)) = solved {
            if factorisations > 0 {
                warm.linear.equilibrium = Some(epoch);
            }
        }
        match solved {
            Ok((true, _, _)) => {}
            Ok((false, products, _)) => return Err(unconverged(products)),
            Err(e) => return Err(SceneError::Config(format!("tangent: {e}"))),
        }
        Ok(self.add_scattered(lift, &dz))
    }

    /// The tangents for several `changes` at once, at the current equilibrium's reduction
    /// (folded: each change's flow across a mirror's plane solved on the displacements that
    /// mirror reverses and added, as in [`Scene::tangent_at`]), to relative accuracy `rtol`.
    /// One lockstep Krylov solve per part for all changes (`solver::BlockGmres`). Each with
    /// the direct change of the loads `∂f/∂p dp` (N per node, fixed rows zero) its right-hand
    /// side was built from, for the outputs' change.
    pub(super) fn tangents_at(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        changes: &[Inputs],
        rtol: f64,
    ) -> Result<Vec<Tangent>, SceneError> {
        let split: Vec<Vec<(Parity, Inputs)>> =
            changes.iter().map(|c| self.parity_parts(c)).collect();
        let mut tangents = vec![Tangent::zero(x.len()); changes.len()];
        for parity in [Parity::Even, Parity::Odd, Parity::OddInY] {
            let part: Vec<Inputs> = split
                .iter()
                .map(|parts| {
                    parts
                        .iter()
                        .find(|(p, _)| *p == parity)
                        .map_or(Inputs::no_change(), |(_, c)| *c)
                })
                .collect();
            if part.iter().all(|c| *c == Inputs::no_change()) {
                continue;
            }
            let d = self.on_part(parity, |s| s.tangents_of_half(x, inputs, &part, rtol))?;
            for (a, b) in tangents.iter_mut().zip(&d) {
                a.add(b);
            }
        }
        Ok(tangents)
    }

    /// The tangents for several `changes` (at most [`MAX_COLUMNS`]) on the unknowns as the
    /// energy has them, in one lockstep Krylov solve (`solver::BlockGmres`) preconditioned by
    /// a factorisation of this equilibrium (formed now unless the kept one is): each factor
    /// pass serves every column still running. Changes that are no change cost nothing and
    /// give zero. Like [`Scene::tangent`], a function of the equilibrium alone: the same bits
    /// after a state is restored, whatever steps came before.
    fn tangents_of_half(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        changes: &[Inputs],
        rtol: f64,
    ) -> Result<Vec<Tangent>, SceneError> {
        assert!(changes.len() <= MAX_COLUMNS, "{} changes", changes.len());
        let dim = self.energy.dim();
        let n = x.len();
        let wanted: Vec<usize> = (0..changes.len())
            .filter(|&j| changes[j] != Inputs::no_change())
            .collect();
        if wanted.is_empty() {
            return Ok(vec![Tangent::zero(n); changes.len()]);
        }
        self.ensure_warm_step()?;
        let columns = wanted.len();
        let new_block = self
            .warm
            .as_ref()
            .is_some_and(|w| w.block.as_ref().is_none_or(|b| b.columns() < columns));
        // This call's columns (right-hand sides and solutions of the unknowns, lifts, tangents
        // and direct load changes of the nodes), and the lockstep workspace if it is built now.
        let mut needed = (changes.len() * (2 * dim + 9 * n) * std::mem::size_of::<f64>()) as u64;
        if new_block {
            needed = needed.saturating_add(BlockGmres::bytes_for(dim, columns, BLOCK_RESTART));
        }
        // Where the factor of the equilibrium is its Jacobian — the elastic Hessian under dead
        // loads, its LU with the Morison coupling under Morison drag (`jacobian_lu.rs`) — it is
        // formed exactly (double precision): the tangents converge in one or two products a
        // column instead of five or six. Under Morison drag on the paper net the five calls
        // after a step took 100 ms with the elastic single-precision factor, 69–95 ms with the
        // single-precision LU, 62–66 ms with the exact one (`cargo bench --bench derivatives`,
        // one run each). Under the catch pressure the factor lacks the catch's coupling and
        // the products are counted by it, not by the factor's precision; there the single
        // precision one serves, and it stays the next warm step's fast preconditioner.
        let exact = !self.loads.follow_the_net(inputs) || self.lu_applies(inputs);
        if let Some(warm) = self.warm.as_ref().filter(|_| exact) {
            needed = needed.saturating_add(warm.linear.exact_bytes_to_allocate() as u64);
        }
        let limit = limit_bytes(self.settings.memory_limit_mb);
        self.memory
            .room_for(BLOCK_WORKSPACE, needed, limit, self.workspaces())?;
        let mut lifts = Vec::with_capacity(columns);
        let mut directs = Vec::with_capacity(columns);
        let mut rhs = vec![0.0; dim * columns];
        for (&j, column) in wanted.iter().zip(rhs.chunks_mut(dim.max(1))) {
            let (lift, b, direct) = self.tangent_rhs(x, inputs, &changes[j])?;
            self.energy.gather(&b, 1.0, column);
            lifts.push(lift);
            directs.push(direct);
        }
        let mut tangents = vec![Tangent::zero(n); changes.len()];
        self.allow_lu(inputs, exact);
        self.energy.set_reference(x);
        let epoch = self.epoch;
        let warm = self.warm.as_mut().expect("built above");
        if warm.linear.equilibrium != Some(epoch) {
            // Not even the shift of earlier factorisations carries over.
            warm.forget_factorisation();
        }
        if new_block {
            // Sized for the columns asked (the reversed half of a folded scene has one); the
            // smaller one is dropped before the new one is allocated.
            warm.block = None;
            warm.block = Some(BlockGmres::new(dim, columns, BLOCK_RESTART));
        }
        let block = warm.block.as_mut().expect("built above");
        let mut dz = vec![0.0; rhs.len()];
        let mut system = Equilibrium::new(
            &mut self.energy,
            &mut self.loads,
            &self.geometry,
            inputs,
            &mut warm.linear,
        );
        let zero = vec![0.0; dim];
        system.linearise(&zero, 0.0);
        if !system.factorised() {
            let factorised = if exact {
                system.refactorise_exact()
            } else {
                system.refactorise()
            };
            factorised.map_err(|e| SceneError::Config(format!("tangent: {e}")))?;
            system.linear.equilibrium = Some(epoch);
        }
        let report = block.solve(&mut system, &rhs, &mut dz, rtol, TANGENT_PRODUCTS);
        if let Some(e) = system.error.take() {
            return Err(e);
        }
        if !report.converged {
            return Err(unconverged(report.products));
        }
        for (((&j, lift), direct), d) in wanted
            .iter()
            .zip(lifts)
            .zip(directs)
            .zip(dz.chunks(dim.max(1)))
        {
            tangents[j] = Tangent {
                dx: self.add_scattered(lift, d),
                direct_loads: direct,
            };
        }
        Ok(tangents)
    }

    /// The lift of `change` (the opening's motion carried smoothly into the net, the fixed
    /// knots' exactly), the right-hand side `b = −(H_el − ∂f/∂x) lift + ∂f/∂p dp` per node
    /// (free rows) of the tangent's linear system for `δ = dx − lift`, and its direct part
    /// `∂f/∂p dp` (N per node, fixed rows zero).
    #[allow(clippy::type_complexity)]
    fn tangent_rhs(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        change: &Inputs,
    ) -> Result<(Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<Vector3<f64>>), SceneError> {
        let n = x.len();
        let moves_opening = change.opening_a != 0.0 || change.opening_b != 0.0;
        let (motion, dradial) = self
            .geometry
            .opening_motion(change.opening_a, change.opening_b);
        // dx = lift + δ: the lift carries the opening's motion smoothly into the net (the
        // fixed knots' motion exactly), so that δ answers soft forces only; solving for the
        // whole dx against the stiff pull of the moved first twines would need a relative
        // accuracy below what the soft modes can be resolved to.
        // Without an opening change the lift is zero, and so are its products.
        let mut lift = vec![Vector3::zeros(); n];
        let mut b = vec![Vector3::zeros(); n];
        if moves_opening {
            lift = self
                .geometry
                .opening_extension(x, change.opening_a, change.opening_b);
            for ((l, m), &fixed) in lift.iter_mut().zip(&motion).zip(&self.geometry.net().fixed) {
                if fixed {
                    *l = *m;
                }
            }
            self.energy.add_stiffness_product(x, &lift, &mut b);
            b.iter_mut().for_each(|f| *f = -*f);
            self.loads
                .add_motion_product(&self.geometry, x, inputs, &lift, true, &mut b)?;
        }
        let mut direct = vec![Vector3::zeros(); n];
        self.loads.add_input_derivative(
            &self.geometry,
            x,
            inputs,
            change,
            moves_opening.then_some(&dradial[..]),
            &mut direct,
        )?;
        for (bi, d) in b.iter_mut().zip(&direct) {
            *bi += d;
        }
        Ok((lift, b, direct))
    }

    /// `lift + δ` with `δ` scattered from the unknowns `dz`.
    fn add_scattered(&self, mut lift: Vec<Vector3<f64>>, dz: &[f64]) -> Vec<Vector3<f64>> {
        let mut delta = vec![Vector3::zeros(); lift.len()];
        self.energy.scatter(dz, &mut delta);
        for (d, e) in lift.iter_mut().zip(&delta) {
            *d += e;
        }
        lift
    }
}

fn unconverged(products: usize) -> SceneError {
    SceneError::Config(format!(
        "the tangent's linear solve did not converge in {products} Krylov products"
    ))
}
