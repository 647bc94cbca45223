//! The loads of a scene: the flow loads of its [`LoadModel`] and the catch pressure on the
//! netting behind the catch front, evaluated at any shape, with their derivative.

use super::config::CatchSettings;
use super::geometry::NetGeometry;
use super::{Inputs, SceneError};
use crate::model::{CatchRegion, LoadModel};
use nalgebra::Vector3;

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
    fn catch_pressure(&self, inputs: &Inputs) -> f64 {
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
        let net = geometry.net();
        self.model
            .add_jacobian_product(net, positions, inputs.flow, v, out);
        let pressure = self.catch_pressure(inputs);
        if pressure > 0.0 {
            if let Some(region) = self.region(geometry, inputs.blocked_meshes)? {
                let moving: Vec<Vector3<f64>> = v
                    .iter()
                    .zip(&net.fixed)
                    .map(|(v, &fx)| if fx { Vector3::zeros() } else { *v })
                    .collect();
                let mut extra = vec![Vector3::zeros(); out.len()];
                region.add_jacobian_product(positions, pressure, &moving, &mut extra);
                for ((o, e), &fx) in out.iter_mut().zip(&extra).zip(&net.fixed) {
                    if !fx {
                        *o += e;
                    }
                }
            }
        }
        Ok(())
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
