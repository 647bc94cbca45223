//! Preconditioned conjugate gradients for symmetric positive (semi-)definite systems, matrix
//! free: the caller gives `A v` and `M⁻¹ v` ([`LinearOperator`]). Used by the corrector when
//! the Jacobian is symmetric (dead loads: the elastic Hessian), with a kept Cholesky factor of
//! an earlier Hessian as `M`.
//!
//! Stopping test on the true quantity the caller cares about: the residual `b − A x` in the
//! 2-norm against `rtol ‖b‖₂` or an absolute floor; CG's residual is not monotone, so the best
//! iterate seen (smallest residual) is what is returned. Flexible (the Polak–Ribière form of β,
//! Notay 2000): a preconditioner that is not exactly linear — a single-precision factor —
//! keeps the convergence of an exact one.

use super::dot;
use super::gmres::LinearOperator;

/// Outcome of a CG solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KrylovReport {
    /// Products with `A` (= preconditioner applications) done.
    pub products: usize,
    /// `‖b − A x‖₂` of the returned iterate.
    pub residual: f64,
    /// Whether the returned iterate meets the stopping test.
    pub converged: bool,
}

/// Workspace of preconditioned CG for one dimension.
pub struct Pcg {
    r: Vec<f64>,
    z: Vec<f64>,
    /// The previous preconditioned residual, for the flexible β.
    z_old: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
    best: Vec<f64>,
}

impl Pcg {
    /// Workspace for `dim` unknowns.
    pub fn new(dim: usize) -> Self {
        Pcg {
            r: vec![0.0; dim],
            z: vec![0.0; dim],
            z_old: vec![0.0; dim],
            p: vec![0.0; dim],
            ap: vec![0.0; dim],
            best: vec![0.0; dim],
        }
    }

    /// Solves `A x = b` from `x = 0` until `‖b − A x‖₂ ≤ max(rtol ‖b‖₂, atol)`, at most
    /// `max_products` products. `x` holds the iterate with the smallest residual seen.
    /// Stops early (not converged) on a direction of non-positive curvature.
    pub fn solve<A: LinearOperator>(
        &mut self,
        a: &mut A,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        atol: f64,
        max_products: usize,
    ) -> KrylovReport {
        self.solve_with_first(a, b, x, rtol, atol, max_products, false)
    }

    /// As [`Pcg::solve`]; with `given_first`, `x` holds `M⁻¹ b` on entry (the caller has
    /// applied the preconditioner to `b` already, as a chord step does): one preconditioner
    /// application fewer, the same iterates.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with_first<A: LinearOperator>(
        &mut self,
        a: &mut A,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        atol: f64,
        max_products: usize,
        given_first: bool,
    ) -> KrylovReport {
        if given_first {
            self.z.copy_from_slice(x);
        }
        x.iter_mut().for_each(|v| *v = 0.0);
        self.best.iter_mut().for_each(|v| *v = 0.0);
        self.r.copy_from_slice(b);
        let target = (rtol * dot(b, b).sqrt()).max(atol);
        let mut best = dot(b, b).sqrt();
        let mut report = KrylovReport {
            products: 0,
            residual: best,
            converged: best <= target,
        };
        if report.converged || !best.is_finite() {
            return report;
        }
        if !given_first {
            self.z.copy_from_slice(&self.r);
            a.precondition(&mut self.z);
        }
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        while report.products < max_products {
            a.apply(&self.p, &mut self.ap);
            report.products += 1;
            let curvature = dot(&self.p, &self.ap);
            if !(curvature > 0.0 && rz > 0.0) {
                break;
            }
            let alpha = rz / curvature;
            for ((xi, ri), (pi, api)) in x
                .iter_mut()
                .zip(self.r.iter_mut())
                .zip(self.p.iter().zip(&self.ap))
            {
                *xi += alpha * pi;
                *ri -= alpha * api;
            }
            let norm = dot(&self.r, &self.r).sqrt();
            if !norm.is_finite() {
                break;
            }
            if norm < best {
                best = norm;
                self.best.copy_from_slice(x);
            }
            if norm <= target {
                break;
            }
            std::mem::swap(&mut self.z, &mut self.z_old);
            self.z.copy_from_slice(&self.r);
            a.precondition(&mut self.z);
            let next = dot(&self.r, &self.z);
            // β = r_{k+1}·(z_{k+1} − z_k) / r_k·z_k (equal to the classical one for a linear M).
            let overlap = dot(&self.r, &self.z_old);
            let beta = (next - overlap) / rz;
            rz = next;
            for (pi, zi) in self.p.iter_mut().zip(&self.z) {
                *pi = zi + beta * *pi;
            }
        }
        x.copy_from_slice(&self.best);
        report.residual = best;
        report.converged = best <= target;
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1-D Laplacian plus a diagonal, with a Jacobi preconditioner.
    struct Laplacian {
        n: usize,
    }

    impl LinearOperator for Laplacian {
        fn apply(&mut self, v: &[f64], out: &mut [f64]) {
            for i in 0..self.n {
                let left = if i > 0 { v[i - 1] } else { 0.0 };
                let right = if i + 1 < self.n { v[i + 1] } else { 0.0 };
                out[i] = (2.5 + (i % 3) as f64) * v[i] - left - right;
            }
        }
        fn precondition(&mut self, v: &mut [f64]) {
            for (i, x) in v.iter_mut().enumerate() {
                *x /= 2.5 + (i % 3) as f64;
            }
        }
    }

    #[test]
    fn solves_a_symmetric_positive_definite_system() {
        let n = 60;
        let mut a = Laplacian { n };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.21).cos()).collect();
        let mut x = vec![0.0; n];
        let report = Pcg::new(n).solve(&mut a, &b, &mut x, 1e-12, 0.0, 200);
        assert!(report.converged, "{report:?}");
        // CG is exact after n steps in exact arithmetic; diagonally dominant (κ ≤ 9) here.
        assert!(report.products <= n, "{report:?}");
        let mut ax = vec![0.0; n];
        a.apply(&x, &mut ax);
        let err = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        // The stopping rule itself: ‖b − Ax‖₂ ≤ 1e-12 ‖b‖₂ (‖b‖₂ ≈ 5.5), recomputed.
        assert!(err <= 1e-12 * 5.6, "{err}");
    }

    /// Counts its preconditioner applications.
    struct Counted(Laplacian, usize);

    impl LinearOperator for Counted {
        fn apply(&mut self, v: &[f64], out: &mut [f64]) {
            self.0.apply(v, out)
        }
        fn precondition(&mut self, v: &mut [f64]) {
            self.1 += 1;
            self.0.precondition(v)
        }
    }

    /// Given `M⁻¹ b` in `x`, CG takes the same iterates bit for bit with one preconditioner
    /// application fewer.
    #[test]
    fn a_given_first_preconditioned_residual_saves_one_application() {
        let n = 60;
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.21).cos()).collect();
        let mut plain = Counted(Laplacian { n }, 0);
        let mut x = vec![0.0; n];
        let report = Pcg::new(n).solve(&mut plain, &b, &mut x, 1e-10, 0.0, 200);
        let mut given = Counted(Laplacian { n }, 0);
        let mut y = b.clone();
        given.0.precondition(&mut y);
        let report_given =
            Pcg::new(n).solve_with_first(&mut given, &b, &mut y, 1e-10, 0.0, 200, true);
        assert_eq!(report, report_given);
        assert!(x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()));
        assert_eq!(given.1 + 1, plain.1);
    }

    #[test]
    fn absolute_floor_and_cap_are_honoured() {
        let n = 60;
        let mut a = Laplacian { n };
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let report = Pcg::new(n).solve(&mut a, &b, &mut x, 0.0, 1e-3, 200);
        assert!(report.converged && report.residual <= 1e-3, "{report:?}");
        let capped = Pcg::new(n).solve(&mut a, &b, &mut x, 0.0, 0.0, 2);
        assert_eq!(capped.products, 2);
        assert!(!capped.converged);
    }
}
