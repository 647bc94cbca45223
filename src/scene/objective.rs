//! The model's energy seen through the solvers' traits: the adapter between `model` and the
//! generic minimisers of `solver`.

use crate::model::TotalEnergy;
use crate::solver::{Objective, SparseHessian};

/// Adapts the model's energy to the solvers' traits (public for benchmarks and tests).
pub struct EnergyObjective<'a>(pub &'a TotalEnergy);

impl Objective for EnergyObjective<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.0.value_gradient(x, grad)
    }
    fn residual(&self, grad: &[f64]) -> f64 {
        self.0.nodal_force_measure(grad)
    }
    fn value_offset(&self) -> f64 {
        self.0.value_offset()
    }
}

impl SparseHessian for EnergyObjective<'_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        let p = self.0.pattern();
        (&p.col_ptr, &p.row_idx)
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.hessian_values(x, values)
    }
    fn set_regularisation(&mut self, scale: f64) {
        self.0.set_slack_scale(scale)
    }
}
