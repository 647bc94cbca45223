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
//! warm steps' kept factorisation as preconditioner per direction; no finite differences.

use super::corrector::Equilibrium;
use super::{Inputs, Scene, SceneError};
use crate::model::Parity;
use nalgebra::Vector3;

/// Relative accuracy (2-norm) of the tangent's linear solve, near double precision: outputs
/// read through the stiff twines (tension, stretch) multiply an error of `dx` by k1/l0.
const TANGENT_RTOL: f64 = 1e-12;

/// Krylov products at most per tangent solve.
const TANGENT_PRODUCTS: usize = 200;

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
    /// On the symmetric half a change with a flow across the plane is split: its symmetric
    /// part solved on the kept half, its flow.z on the reversed half (the Jacobian keeps both
    /// apart at a symmetric equilibrium), each with its own factorisation of this equilibrium.
    fn tangent_at(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        change: &Inputs,
        rtol: f64,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        if !(self.energy.is_folded() && change.flow.z != 0.0) {
            return self.tangent_of_half(x, inputs, change, rtol);
        }
        let kept = Inputs {
            flow: Vector3::new(change.flow.x, change.flow.y, 0.0),
            ..*change
        };
        let across = Inputs {
            flow: Vector3::new(0.0, 0.0, change.flow.z),
            ..Inputs::no_change()
        };
        let mut dx = if kept == Inputs::no_change() {
            vec![Vector3::zeros(); x.len()]
        } else {
            self.tangent_of_half(x, inputs, &kept, rtol)?
        };
        std::mem::swap(&mut self.warm, &mut self.warm_odd);
        self.energy.set_parity(Parity::Odd);
        let reversed = self.tangent_of_half(x, inputs, &across, rtol);
        self.energy.set_parity(Parity::Even);
        std::mem::swap(&mut self.warm, &mut self.warm_odd);
        for (d, r) in dx.iter_mut().zip(&reversed?) {
            *d += r;
        }
        Ok(dx)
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
        let n = x.len();
        let moves_opening = change.opening_a != 0.0 || change.opening_b != 0.0;
        let (motion, dradial) = self
            .geometry
            .opening_motion(change.opening_a, change.opening_b);
        // dx = lift + δ: the lift carries the opening's motion smoothly into the net (the
        // fixed knots' motion exactly), so that δ answers soft forces only; solving for the
        // whole dx against the stiff pull of the moved first twines would need a relative
        // accuracy below what the soft modes can be resolved to.
        let mut lift = self
            .geometry
            .opening_extension(x, change.opening_a, change.opening_b);
        for ((l, m), &fixed) in lift.iter_mut().zip(&motion).zip(&self.geometry.net().fixed) {
            if fixed {
                *l = *m;
            }
        }
        // b = −(H_el − ∂f/∂x) lift + ∂f/∂p dp, per node (free rows).
        let mut stiff = vec![Vector3::zeros(); n];
        self.energy.add_stiffness_product(x, &lift, &mut stiff);
        let mut b: Vec<Vector3<f64>> = stiff.iter().map(|f| -f).collect();
        self.loads
            .add_motion_product(&self.geometry, x, inputs, &lift, true, &mut b)?;
        self.loads.add_input_derivative(
            &self.geometry,
            x,
            inputs,
            change,
            moves_opening.then_some(&dradial[..]),
            &mut b,
        )?;
        self.ensure_warm_step()?;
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
            Ok((false, products, _)) => {
                return Err(SceneError::Config(format!(
                    "the tangent's linear solve did not converge in {products} Krylov products"
                )))
            }
            Err(e) => return Err(SceneError::Config(format!("tangent: {e}"))),
        }
        let mut delta = vec![Vector3::zeros(); n];
        self.energy.scatter(&dz, &mut delta);
        let mut dx = lift;
        for (d, e) in dx.iter_mut().zip(&delta) {
            *d += e;
        }
        Ok(dx)
    }
}
