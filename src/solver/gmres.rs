//! Restarted flexible GMRES with right preconditioning, for the non-symmetric Newton systems
//! of loads that follow the net. Matrix-free: the caller gives `A v` and `M⁻¹ v`.
//!
//! Right preconditioning (`A M⁻¹ y = b`, `x = M⁻¹ y`) keeps the residual GMRES minimises the
//! true one, so its stopping test `‖b − A x‖₂ ≤ rtol ‖b‖₂` means what it says. Flexible
//! (FGMRES, Saad 1993): the preconditioned vectors `z_k = M⁻¹ v_k` are kept and the iterate is
//! built from them, so a preconditioner that is not exactly linear — a single-precision
//! factor, whose rounding is not — does not make the true residual drift from the one GMRES
//! tracks.

use super::{dot, norm};
/// The operator and preconditioner of a linear system.
pub trait LinearOperator {
    /// `out = A v`.
    fn apply(&mut self, v: &[f64], out: &mut [f64]);
    /// `v ← M⁻¹ v`.
    fn precondition(&mut self, v: &mut [f64]);
}

/// Outcome of a GMRES solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresReport {
    /// Matrix–vector products (= preconditioner applications) done.
    pub products: usize,
    /// `‖b − A x‖₂ / ‖b‖₂` reached (GMRES's own estimate).
    pub relative_residual: f64,
    pub converged: bool,
}

/// Workspace of restarted GMRES(m) for one dimension.
pub struct Gmres {
    restart: usize,
    /// Krylov basis, `restart + 1` vectors.
    basis: Vec<Vec<f64>>,
    /// Hessenberg matrix, column-major `(restart + 1) × restart`.
    hessenberg: Vec<f64>,
    cosines: Vec<f64>,
    sines: Vec<f64>,
    rhs: Vec<f64>,
    work: Vec<f64>,
    /// The preconditioned basis `z_k = M⁻¹ v_k`, `restart` vectors.
    preconditioned: Vec<Vec<f64>>,
}

impl Gmres {
    /// Workspace for `dim` unknowns and `restart` Krylov vectors per cycle.
    pub fn new(dim: usize, restart: usize) -> Self {
        let restart = restart.max(1);
        Gmres {
            restart,
            basis: vec![vec![0.0; dim]; restart + 1],
            hessenberg: vec![0.0; (restart + 1) * restart],
            cosines: vec![0.0; restart],
            sines: vec![0.0; restart],
            rhs: vec![0.0; restart + 1],
            work: vec![0.0; dim],
            preconditioned: vec![vec![0.0; dim]; restart],
        }
    }

    /// Solves `A x = b` from `x = 0` to `‖b − A x‖₂ ≤ rtol ‖b‖₂`, at most `max_products`
    /// products. `x` holds the best iterate on return, converged or not.
    pub fn solve<A: LinearOperator>(
        &mut self,
        a: &mut A,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        max_products: usize,
    ) -> GmresReport {
        x.iter_mut().for_each(|v| *v = 0.0);
        let b_norm = norm(b);
        let mut report = GmresReport {
            products: 0,
            relative_residual: 0.0,
            converged: true,
        };
        if b_norm == 0.0 {
            return report;
        }
        let m = self.restart;
        let h = |i: usize, j: usize| i + j * (m + 1);
        // r0 = b (x = 0); after a restart r = b − A x.
        self.basis[0].copy_from_slice(b);
        loop {
            let beta = norm(&self.basis[0]);
            report.relative_residual = beta / b_norm;
            if report.relative_residual <= rtol {
                return report;
            }
            if report.products >= max_products || !beta.is_finite() {
                report.converged = false;
                return report;
            }
            self.basis[0].iter_mut().for_each(|v| *v /= beta);
            self.rhs.iter_mut().for_each(|v| *v = 0.0);
            self.rhs[0] = beta;
            let mut k = 0;
            while k < m && report.products < max_products {
                // w = A z_k, z_k = M⁻¹ v_k
                self.preconditioned[k].copy_from_slice(&self.basis[k]);
                a.precondition(&mut self.preconditioned[k]);
                a.apply(&self.preconditioned[k], &mut self.work);
                report.products += 1;
                for i in 0..=k {
                    let hik = dot(&self.work, &self.basis[i]);
                    self.hessenberg[h(i, k)] = hik;
                    for (w, v) in self.work.iter_mut().zip(&self.basis[i]) {
                        *w -= hik * v;
                    }
                }
                let next = norm(&self.work);
                self.hessenberg[h(k + 1, k)] = next;
                if next > 0.0 {
                    let (head, tail) = self.basis.split_at_mut(k + 1);
                    let _ = head;
                    for (v, w) in tail[0].iter_mut().zip(&self.work) {
                        *v = w / next;
                    }
                }
                rotate_column(
                    &mut self.hessenberg,
                    &mut self.cosines,
                    &mut self.sines,
                    &mut self.rhs,
                    k,
                );
                k += 1;
                report.relative_residual = self.rhs[k].abs() / b_norm;
                if report.relative_residual <= rtol || next == 0.0 {
                    break;
                }
            }
            add_correction(&self.hessenberg, &self.rhs, &self.preconditioned, k, x);
            if report.relative_residual <= rtol {
                return report;
            }
            // Restart from the true residual r = b − A x.
            a.apply(x, &mut self.work);
            report.products += 1;
            for ((v, bi), w) in self.basis[0].iter_mut().zip(b).zip(&self.work) {
                *v = bi - w;
            }
        }
    }
}

/// Applies the previous `k` Givens rotations to column `k` of the Hessenberg matrix
/// (column-major, `m + 1` rows for `m = cosines.len()`), makes the rotation that zeroes its
/// subdiagonal, and applies it to the rotated right-hand side `g`.
pub(super) fn rotate_column(
    hessenberg: &mut [f64],
    cosines: &mut [f64],
    sines: &mut [f64],
    g: &mut [f64],
    k: usize,
) {
    let m = cosines.len();
    let h = |i: usize, j: usize| i + j * (m + 1);
    for i in 0..k {
        let (c, s) = (cosines[i], sines[i]);
        let (x0, x1) = (hessenberg[h(i, k)], hessenberg[h(i + 1, k)]);
        hessenberg[h(i, k)] = c * x0 + s * x1;
        hessenberg[h(i + 1, k)] = -s * x0 + c * x1;
    }
    let (x0, x1) = (hessenberg[h(k, k)], hessenberg[h(k + 1, k)]);
    let r = x0.hypot(x1);
    let (c, s) = if r == 0.0 {
        (1.0, 0.0)
    } else {
        (x0 / r, x1 / r)
    };
    cosines[k] = c;
    sines[k] = s;
    hessenberg[h(k, k)] = r;
    hessenberg[h(k + 1, k)] = 0.0;
    g[k + 1] = -s * g[k];
    g[k] *= c;
}

/// `x += Z y` with `y = H⁻¹ g` of a cycle of `k` vectors (`H` the rotated, upper triangular
/// `k × k` Hessenberg block, `m + 1` rows for `m = preconditioned.len()`; `Z` the
/// preconditioned basis).
pub(super) fn add_correction(
    hessenberg: &[f64],
    g: &[f64],
    preconditioned: &[Vec<f64>],
    k: usize,
    x: &mut [f64],
) {
    let m = preconditioned.len();
    let h = |i: usize, j: usize| i + j * (m + 1);
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let mut s = g[i];
        for (j, yj) in y.iter().enumerate().skip(i + 1) {
            s -= hessenberg[h(i, j)] * yj;
        }
        let d = hessenberg[h(i, i)];
        y[i] = if d != 0.0 { s / d } else { 0.0 };
    }
    for (j, yj) in y.iter().enumerate() {
        for (xi, z) in x.iter_mut().zip(&preconditioned[j]) {
            *xi += yj * z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small non-symmetric tridiagonal matrix with a Jacobi preconditioner.
    struct Tridiagonal {
        n: usize,
    }

    impl LinearOperator for Tridiagonal {
        fn apply(&mut self, v: &[f64], out: &mut [f64]) {
            for i in 0..self.n {
                let left = if i > 0 { v[i - 1] } else { 0.0 };
                let right = if i + 1 < self.n { v[i + 1] } else { 0.0 };
                out[i] = 4.0 * v[i] - 1.5 * left - 0.5 * right;
            }
        }
        fn precondition(&mut self, v: &mut [f64]) {
            v.iter_mut().for_each(|x| *x /= 4.0);
        }
    }

    #[test]
    fn solves_a_non_symmetric_system_with_restarts() {
        let n = 50;
        let mut a = Tridiagonal { n };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = vec![0.0; n];
        let mut gmres = Gmres::new(n, 5);
        let report = gmres.solve(&mut a, &b, &mut x, 1e-12, 500);
        assert!(report.converged, "{report:?}");
        let mut ax = vec![0.0; n];
        a.apply(&x, &mut ax);
        let err = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        // The stopping rule is ‖b − Ax‖₂ ≤ 1e-12 ‖b‖₂ (‖b‖₂ ≈ 5): the max error is below it.
        assert!(err < 1e-11, "{err}");
    }
}
