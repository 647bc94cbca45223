//! The solved scenes of the physics tests: a scene's equilibrium with its net, law and loads
//! (`Solved`), the four paper scenes solved once for all tests of this binary, the error
//! estimate from the residual (|g|₂, the smallest Hessian eigenvalue μ by inverse iteration, one
//! further Newton step), and the checks of the applied load and of the force balance.

use crate::common::{self, gradient, norm};
use codend::model::{LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, Net};
use codend::scene::{Outputs, Scene, SceneConfig};
use codend::solver::SparseCholesky;
use nalgebra::Vector3;
use std::sync::OnceLock;

/// Solver tolerance of the paper scenes here, N: small enough that the force-balance bound
/// `n_free · residual` (10,301 free knots) stays below 1e-6 of the 309 N load.
pub const PAPER_TOL: f64 = 1e-8;

/// Largest nodal residual of the independent reference solutions, N (the file's "about").
pub const REFERENCE_RESIDUAL: f64 = 2e-10;

pub const EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

/// A solved scene, kept for all tests of this binary (the paper net takes seconds).
pub struct Solved {
    pub codend: Codend,
    pub law: TwineLaw,
    pub loads: LoadModel,
    pub positions: Vec<Vector3<f64>>,
    pub outputs: Outputs,
}

pub fn solve(config: &SceneConfig) -> Solved {
    let scene = Scene::new(config, None).unwrap_or_else(|e| panic!("{config:?}: {e}"));
    let report = scene.last_report();
    assert!(report.converged, "{report:?}");
    Solved {
        codend: scene.codend().expect("a generated cod-end").clone(),
        law: scene.law().clone(),
        loads: config.loads,
        positions: scene.positions().to_vec(),
        outputs: scene.outputs().clone(),
    }
}

pub fn paper(name: &str) -> &'static Solved {
    static CIRCLE: OnceLock<Solved> = OnceLock::new();
    static ELLIPSE: OnceLock<Solved> = OnceLock::new();
    static SQUARE: OnceLock<Solved> = OnceLock::new();
    static FOUR_KNOTS: OnceLock<Solved> = OnceLock::new();
    let cell = match name {
        "paper-circle" => &CIRCLE,
        "paper-ellipse" => &ELLIPSE,
        "paper-square" => &SQUARE,
        "paper-four-knots" => &FOUR_KNOTS,
        _ => panic!("unknown scene {name}"),
    };
    cell.get_or_init(|| {
        let mut config = SceneConfig::builtin(name).expect("built-in scene");
        config.solver.tolerance = PAPER_TOL;
        solve(&config)
    })
}

impl Solved {
    pub fn net(&self) -> &Net {
        &self.codend.net
    }

    pub fn free_count(&self) -> usize {
        self.net().free_count()
    }

    /// Per-node loads of the scene at 1 m/s along x.
    fn node_loads(&self) -> Vec<Vector3<f64>> {
        let net = self.net();
        let radial: Vec<_> = (0..net.nodes.len())
            .map(|i| self.codend.radial_direction(i))
            .collect();
        let mut out = vec![Vector3::zeros(); net.nodes.len()];
        self.loads.nodal_loads(net, &radial, Vector3::x(), &mut out);
        out
    }

    /// The exact energy (no slack regularisation) referenced at the equilibrium.
    fn energy_here(&self) -> TotalEnergy {
        let mut e = TotalEnergy::new(self.net(), self.law.clone(), EXACT);
        e.set_reference(&self.positions);
        e.set_loads(&self.node_loads());
        e
    }

    /// (|g|₂ in N, μ in N/m, largest nodal move of one further Newton step in m).
    pub fn error_estimate(&self) -> (f64, f64, f64) {
        let energy = self.energy_here();
        let n = energy.dim();
        let zero = vec![0.0; n];
        let g = gradient(&energy, &zero);
        let p = energy.pattern();
        let mut values = vec![0.0; p.row_idx.len()];
        energy.hessian_values(&zero, &mut values);
        let mut chol = SparseCholesky::new(n, &p.col_ptr, &p.row_idx).expect("analysis");
        chol.factorise(&values)
            .expect("the Hessian at a taut equilibrium is positive definite");
        let mut step: Vec<f64> = g.iter().map(|v| -v).collect();
        chol.solve_in_place(&mut step);
        let moved = TotalEnergy::max_nodal_force(&step);
        // Inverse iteration: converges to 1/λ_min of H⁻¹; 60 steps settle it to ~1e-10 on
        // these nets (ratio of the two smallest eigenvalues well away from 1).
        let mut v: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1000) as f64 - 499.5).collect();
        let mut mu = f64::INFINITY;
        for _ in 0..60 {
            let length = norm(&v);
            v.iter_mut().for_each(|x| *x /= length);
            let mut w = v.clone();
            chol.solve_in_place(&mut w);
            mu = 1.0 / w.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
            v = w;
        }
        (norm(&g), mu, moved)
    }

    pub fn slack_count(&self) -> usize {
        common::stretches(self.net(), &self.positions)
            .iter()
            .filter(|&&t| t <= 1.0)
            .count()
    }
}

/// Checks opening force = applied load: exactly `Σ_free g_i = F_opening − F_applied`, so the
/// gap is at most `n_free · residual`; and relative 1e-6 as the issue asks.
pub fn check_force_balance(s: &Solved, what: &str) {
    let o = &s.outputs;
    let gap = (o.opening_force - o.applied_load).norm();
    let nf = s.free_count() as f64;
    // The identity's bound, plus rounding of a sum of ~2e4 twine pulls of ≲ 40 N (ε·2e4·40).
    let bound = nf * o.residual + 1e-10;
    assert!(
        gap <= bound,
        "{what}: |F_opening − F_applied| = {gap:e} N > n_free·residual = {bound:e} N"
    );
    let relative = gap / o.applied_load.norm();
    assert!(
        relative <= 1e-6,
        "{what}: opening force {:?} vs applied load {:?} (relative {relative:e})",
        o.opening_force,
        o.applied_load
    );
}

/// The paper's applied load, independently: 0.03 N drag on each free knot along x, and the
/// lift (radial, 0.016 N) cancels over the symmetric knots.
pub fn check_paper_applied_load(s: &Solved, what: &str) {
    let nf = s.free_count() as f64;
    let expected = Vector3::new(0.03 * nf, 0.0, 0.0);
    // Sums of 10,301 terms of ≤ 0.034 N: rounding ≲ 1e-12 N.
    assert!(
        (s.outputs.applied_load - expected).norm() <= 1e-9,
        "{what}: applied load {:?}, expected {expected:?}",
        s.outputs.applied_load
    );
}
