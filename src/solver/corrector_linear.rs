//! The corrector's linear algebra: its Krylov solves with the kept factorisation, the
//! refinement of a step on a piecewise-linear model, and the tangents' solves.

use super::{Corrector, CorrectorParams, FactoredSystem, Linearised};
use crate::solver::norm;

impl Corrector {
    /// Puts the system's model on the pieces the full step's trial point (`self.trial`,
    /// `x + step`) lands in and solves for the step's correction: the products, or None when
    /// the model did not change.
    pub(super) fn refine_step<S: FactoredSystem>(
        &mut self,
        system: &mut S,
        x: &[f64],
        forcing: f64,
        floor: f64,
        params: &CorrectorParams,
    ) -> Option<usize> {
        for (b, r) in self.rhs.iter_mut().zip(&self.r) {
            *b = -r;
        }
        if !system.refine_model(x, &self.trial, &mut self.rhs) {
            return None;
        }
        // The step so far against the refined model: solve for its correction.
        system.jacobian_product(&self.step, &mut self.trial_r);
        let rhs_norm = norm(&self.rhs);
        for (b, a) in self.rhs.iter_mut().zip(&self.trial_r) {
            *b -= a;
        }
        let res_norm = norm(&self.rhs);
        if res_norm.is_nan() || res_norm <= forcing * rhs_norm {
            return None;
        }
        self.mid.copy_from_slice(&self.step);
        let (_, p) = self.linear_solve(system, forcing * rhs_norm / res_norm, floor, params, false);
        for (s, m) in self.step.iter_mut().zip(&self.mid) {
            *s += m;
        }
        Some(p + 1)
    }

    /// Solves `J(x) δ = b` to relative accuracy `rtol` (2-norm) with the kept factorisation as
    /// preconditioner, renewing it first if it is marked stale or missing, and once more if
    /// the Krylov method does not converge with the old one: the linear algebra of a tangent
    /// `dx/dp = −J⁻¹ ∂R/∂p`. Returns (converged, products, factorisations).
    pub fn solve_linear<S: FactoredSystem>(
        &mut self,
        system: &mut S,
        x: &[f64],
        b: &[f64],
        delta: &mut [f64],
        rtol: f64,
        max_products: usize,
    ) -> Result<(bool, usize, usize), String> {
        system.linearise(x, 0.0);
        let mut factorisations = 0;
        let mut fresh = false;
        if self.stale || !system.factorised() {
            system.refactorise()?;
            self.stale = false;
            factorisations += 1;
            fresh = true;
        }
        self.rhs.copy_from_slice(b);
        let params = CorrectorParams {
            max_products,
            ..Default::default()
        };
        let (mut converged, mut products) = self.linear_solve(system, rtol, 0.0, &params, false);
        if !converged && !fresh {
            system.refactorise()?;
            factorisations += 1;
            let (c, p) = self.linear_solve(system, rtol, 0.0, &params, false);
            converged = c;
            products += p;
        }
        delta.copy_from_slice(&self.step);
        Ok((converged, products, factorisations))
    }

    /// `J δ = −R` (rhs in `self.rhs`, δ into `self.step`) to `forcing` relative or `floor`
    /// absolute accuracy: (converged, products). `preconditioned`: `self.step` holds `M⁻¹`
    /// of the rhs already (CG then skips that application).
    pub(super) fn linear_solve<S: FactoredSystem>(
        &mut self,
        system: &mut S,
        forcing: f64,
        floor: f64,
        params: &CorrectorParams,
        preconditioned: bool,
    ) -> (bool, usize) {
        if system.symmetric() {
            let report = self.cg.solve_with_first(
                &mut Linearised(system),
                &self.rhs,
                &mut self.step,
                forcing,
                floor,
                params.max_products,
                preconditioned,
            );
            self.linear_residual = report.residual;
            (report.converged, report.products)
        } else {
            // GMRES stops at ‖r‖₂ ≤ rtol ‖b‖₂: the same test as CG's max(η ‖b‖₂, floor).
            let b_norm = norm(&self.rhs);
            let rtol = if b_norm > 0.0 {
                forcing.max(floor / b_norm)
            } else {
                forcing
            };
            let report = self.gmres.solve(
                &mut Linearised(system),
                &self.rhs,
                &mut self.step,
                rtol,
                params.max_products,
            );
            self.linear_residual = report.relative_residual * b_norm;
            (report.converged, report.products)
        }
    }
}
