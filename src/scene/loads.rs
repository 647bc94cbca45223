//! The loads of a scene: the flow loads of its [`LoadModel`] and the catch pressure on the
//! netting behind the catch front, evaluated at any shape, with their derivative.

use super::config::CatchSettings;
use super::geometry::NetGeometry;
use super::{Inputs, SceneError};
use crate::model::{CatchRegion, LoadModel, TotalEnergy};
use nalgebra::{Matrix3, Vector3};

/// The Jacobian `∂f/∂x` of the loads that follow the net at a linearisation point, applied on
/// an energy's unknowns (`Pᵀ (∂f/∂x) P v`, `P` the map from unknowns to node displacements),
/// with its scratch: the load part of `J = H_el − ∂f/∂x` for the corrector and Newton–Krylov.
pub(crate) struct LoadJacobian {
    /// Positions of the linearisation point, m per node.
    at: Vec<Vector3<f64>>,
    /// The flow loads' twine blocks there (`LoadModel::twine_jacobians`): computed once per
    /// linearisation, applied at every Krylov product.
    blocks: Vec<Matrix3<f64>>,
    direction: Vec<Vector3<f64>>,
    change: Vec<Vector3<f64>>,
}

impl LoadJacobian {
    /// Scratch for a net of `nodes` nodes.
    pub fn new(nodes: usize) -> Self {
        LoadJacobian {
            at: Vec::with_capacity(nodes),
            blocks: Vec::new(),
            direction: vec![Vector3::zeros(); nodes],
            change: vec![Vector3::zeros(); nodes],
        }
    }

    /// Linearises at the displacements `z` of `energy`'s unknowns, for the loads of `inputs`.
    pub fn linearise(
        &mut self,
        energy: &TotalEnergy,
        loads: &SceneLoads,
        geometry: &NetGeometry,
        inputs: &Inputs,
        z: &[f64],
    ) {
        energy.positions(z, &mut self.at);
        match energy.evaluated_twines() {
            Some(twines) => loads.model.twine_jacobians_of(
                geometry.net(),
                &self.at,
                inputs.flow,
                twines,
                &mut self.blocks,
            ),
            None => {
                loads
                    .model
                    .twine_jacobians(geometry.net(), &self.at, inputs.flow, &mut self.blocks)
            }
        }
    }

    /// The Morison blocks at the linearisation point (empty for dead loads): of every twine,
    /// or, on a folded energy, of its evaluated twines in their order
    /// (`TotalEnergy::evaluated_twines`).
    pub fn blocks(&self) -> &[Matrix3<f64>] {
        &self.blocks
    }

    /// `out −= Pᵀ (∂f/∂x) P v` at the point of the last [`LoadJacobian::linearise`], for the
    /// loads of `inputs`.
    pub fn subtract_product(
        &mut self,
        energy: &TotalEnergy,
        loads: &mut SceneLoads,
        geometry: &NetGeometry,
        inputs: &Inputs,
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), SceneError> {
        self.direction
            .iter_mut()
            .for_each(|d| *d = Vector3::zeros());
        self.change.iter_mut().for_each(|d| *d = Vector3::zeros());
        energy.scatter(v, &mut self.direction);
        let result = loads.add_linearised_product(
            geometry,
            &self.at,
            inputs,
            (energy.evaluated_twines(), &self.blocks),
            &self.direction,
            &mut self.change,
        );
        energy.gather(&self.change, -1.0, out);
        result
    }
}

/// The loads of a scene.
pub(crate) struct SceneLoads {
    pub model: LoadModel,
    pub catch: CatchSettings,
    /// The catch region of the last blocked-meshes value asked for.
    region: Option<CatchRegion>,
}

impl SceneLoads {
    pub fn new(model: LoadModel, catch: CatchSettings) -> Self {
        SceneLoads {
            model,
            catch,
            region: None,
        }
    }

    /// Whether the loads at `inputs` depend on the net's shape.
    pub fn follow_the_net(&self, inputs: &Inputs) -> bool {
        self.model.follows_the_net() || self.catch_pressure(inputs) > 0.0
    }

    /// The catch region and pressure (Pa) at `inputs`, if there is a catch (for the guess).
    pub fn catch_at(
        &mut self,
        geometry: &NetGeometry,
        inputs: &Inputs,
    ) -> Result<Option<(CatchRegion, f64)>, SceneError> {
        let pressure = self.catch_pressure(inputs);
        if pressure <= 0.0 {
            return Ok(None);
        }
        Ok(self
            .region(geometry, inputs.blocked_meshes)?
            .map(|r| (r.clone(), pressure)))
    }

    /// Catch pressure at `inputs`, Pa (0 without blocked meshes).
    pub fn catch_pressure(&self, inputs: &Inputs) -> f64 {
        if inputs.blocked_meshes > 0.0 {
            self.catch.pressure(inputs.flow.norm())
        } else {
            0.0
        }
    }

    /// Checks that the scene's net can carry `blocked` meshes of catch (builds the region).
    pub fn check_catch(&mut self, geometry: &NetGeometry, blocked: f64) -> Result<(), SceneError> {
        self.region(geometry, blocked).map(|_| ())
    }

    fn region(
        &mut self,
        geometry: &NetGeometry,
        blocked: f64,
    ) -> Result<Option<&CatchRegion>, SceneError> {
        if blocked == 0.0 {
            return Ok(None);
        }
        let Some(codend) = geometry.codend() else {
            return Err(SceneError::BadInput(format!(
                "catch blocked meshes = {blocked}, but a catch needs a generated cod-end net \
                 (mesh rows), not a net file"
            )));
        };
        if self.region.as_ref().map(|r| r.blocked_meshes()) != Some(blocked) {
            self.region = Some(CatchRegion::new(codend, blocked).map_err(SceneError::BadInput)?);
        }
        Ok(self.region.as_ref())
    }

    /// All loads on every node with the net at `positions`, N, into `out`; fixed nodes zero.
    pub fn at(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        let net = geometry.net();
        self.model
            .nodal_loads_at(net, geometry.radial(), positions, inputs.flow, out);
        let pressure = self.catch_pressure(inputs);
        if pressure > 0.0 {
            if let Some(region) = self.region(geometry, inputs.blocked_meshes)? {
                region.add_loads(positions, pressure, out);
                for (f, _) in out.iter_mut().zip(&net.fixed).filter(|(_, &fx)| fx) {
                    *f = Vector3::zeros();
                }
            }
        }
        Ok(())
    }

    /// Adds `(∂f/∂x) v` (N) of all loads at `positions`; `v` per node, m (fixed entries ignored).
    pub fn add_jacobian_product(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        self.add_motion_product(geometry, positions, inputs, v, false, out)
    }

    /// As [`SceneLoads::add_jacobian_product`]; with `fixed_move` the fixed nodes move by their
    /// entries of `v` too (an opening that changes). Rows of fixed nodes are left zero.
    pub fn add_motion_product(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        v: &[Vector3<f64>],
        fixed_move: bool,
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        let net = geometry.net();
        self.model
            .add_motion_product(net, positions, inputs.flow, v, fixed_move, out);
        self.add_catch_product(geometry, positions, inputs, v, fixed_move, out)
    }

    /// [`SceneLoads::add_jacobian_product`] with the flow loads' twine blocks computed at
    /// `positions` beforehand: of every twine (`LoadModel::twine_jacobians`, the same bits),
    /// or of the weighted twines given (`LoadModel::twine_jacobians_of`: on a folded energy,
    /// whose gather of the product adds the same for each twine of an orbit).
    pub fn add_linearised_product(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        (twines, blocks): (Option<&[(usize, f64)]>, &[Matrix3<f64>]),
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        match twines {
            Some(twines) => {
                LoadModel::add_weighted_linearised_product(geometry.net(), twines, blocks, v, out)
            }
            None => LoadModel::add_linearised_product(geometry.net(), blocks, v, out),
        }
        self.add_catch_product(geometry, positions, inputs, v, false, out)
    }

    /// The catch pressure's part of [`SceneLoads::add_motion_product`].
    fn add_catch_product(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        v: &[Vector3<f64>],
        fixed_move: bool,
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        let net = geometry.net();
        let pressure = self.catch_pressure(inputs);
        if pressure > 0.0 {
            if let Some(region) = self.region(geometry, inputs.blocked_meshes)? {
                let still = (!fixed_move).then_some(&net.fixed[..]);
                region.add_jacobian_product(positions, pressure, v, still, out);
                for (o, _) in out.iter_mut().zip(&net.fixed).filter(|(_, &fx)| fx) {
                    *o = Vector3::zeros();
                }
            }
        }
        Ok(())
    }

    /// Adds the first-order change of all loads (N) at `positions` when the inputs change by
    /// `d` (a difference of inputs: flow m/s, blocked meshes) and the lift directions by
    /// `dradial` (per node, from an opening change; `None`: unchanged). Fixed rows stay zero.
    /// The catch's blocked meshes enter piecewise linearly: at a whole number the derivative
    /// is the one towards more catch (towards less at the net's end).
    pub fn add_input_derivative(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        d: &Inputs,
        dradial: Option<&[Vector3<f64>]>,
        out: &mut [Vector3<f64>],
    ) -> Result<(), SceneError> {
        let net = geometry.net();
        self.model.add_input_derivative(
            net,
            geometry.radial(),
            positions,
            inputs.flow,
            d.flow,
            dradial,
            out,
        );
        let speed = inputs.flow.norm();
        let pressure = self.catch_pressure(inputs);
        let mut catch = vec![Vector3::zeros(); out.len()];
        if pressure > 0.0 && speed > 0.0 {
            // p ∝ |U|²: dp/p = 2 U·dU / |U|².
            let ratio = 2.0 * inputs.flow.dot(&d.flow) / (speed * speed);
            if let Some(region) = self.region(geometry, inputs.blocked_meshes)? {
                region.add_loads(positions, pressure * ratio, &mut catch);
            }
        }
        if d.blocked_meshes != 0.0 && speed > 0.0 {
            let full = self.catch.pressure(speed);
            let codend = geometry.codend().ok_or_else(|| {
                SceneError::BadInput(
                    "a catch needs a generated cod-end net (mesh rows), not a net file".into(),
                )
            })?;
            let n = inputs.blocked_meshes;
            let most = codend.spec.meshes_along as f64;
            let (low, high) = if n.fract() > 0.0 {
                (n.floor(), n.ceil())
            } else if n < most {
                (n, n + 1.0)
            } else {
                (n - 1.0, n)
            };
            for (m, sign) in [(high, 1.0), (low, -1.0)] {
                if m > 0.0 {
                    let region = CatchRegion::new(codend, m).map_err(SceneError::BadInput)?;
                    region.add_loads(positions, sign * full * d.blocked_meshes, &mut catch);
                }
            }
        }
        for ((o, c), &fx) in out.iter_mut().zip(&catch).zip(&net.fixed) {
            if !fx {
                *o += c;
            }
        }
        Ok(())
    }

    /// Change of the catch front radius (m) when the knots move by `dx` and the blocked
    /// meshes by `d_blocked` (0 without a catch).
    pub fn front_radius_change(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
        dx: &[Vector3<f64>],
        d_blocked: f64,
    ) -> f64 {
        match self.region(geometry, inputs.blocked_meshes) {
            Ok(Some(region)) => region.front_radius_change(positions, dx, d_blocked),
            _ => 0.0,
        }
    }

    /// Catch front radius at `positions`, m (0 without a catch).
    pub fn front_radius(
        &mut self,
        geometry: &NetGeometry,
        positions: &[Vector3<f64>],
        inputs: &Inputs,
    ) -> f64 {
        match self.region(geometry, inputs.blocked_meshes) {
            Ok(Some(region)) => region.front_radius(positions),
            _ => 0.0,
        }
    }
}
