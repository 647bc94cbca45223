//! Helpers shared by the integration tests: an adapter from the model's energy to the solvers'
//! traits, dense rebuilds of the sparse Hessian, finite differences, a hand-written twine law,
//! small cod-end scenes and the independent reference solutions.
//!
//! Everything here is written from the documented contracts (the paper, the issue and the doc
//! comments), never from numbers our own code produced.

#![allow(dead_code)]

pub mod cold_start;
pub mod symmetric;

use codend::model::{LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, Net, Opening};
use codend::scene::{NetSource, SceneConfig};
use codend::solver::{
    ConjugateGradient, ConjugateGradientParams, Newton, NewtonParams, Objective, Progress, Report,
};
use nalgebra::{DMatrix, Vector3};
use std::path::PathBuf;

/// The model's energy seen by the solvers: the scene's adapter (residual = largest nodal
/// force, N; Newton's regularisation scale = the energy's slack scale).
pub use codend::scene::EnergyObjective as EnergyProblem;

/// Gradient of the energy at `z`, N.
pub fn gradient(energy: &TotalEnergy, z: &[f64]) -> Vec<f64> {
    let mut g = vec![0.0; energy.dim()];
    energy.value_gradient(z, &mut g);
    g
}

/// Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The full symmetric Hessian rebuilt from the stored lower triangle. Panics if the pattern
/// is not a lower triangle (a row above the diagonal) or names a row out of range.
pub fn dense_hessian(energy: &TotalEnergy, z: &[f64]) -> DMatrix<f64> {
    let p = energy.pattern();
    let n = energy.dim();
    let mut values = vec![0.0; p.row_idx.len()];
    energy.hessian_values(z, &mut values);
    let mut h = DMatrix::zeros(n, n);
    for col in 0..n {
        for k in p.col_ptr[col]..p.col_ptr[col + 1] {
            let row = p.row_idx[k];
            assert!(row < n, "row {row} out of range in column {col}");
            assert!(row >= col, "entry ({row}, {col}) above the diagonal");
            h[(row, col)] += values[k];
            if row != col {
                h[(col, row)] += values[k];
            }
        }
    }
    h
}

/// Central finite differences of the gradient, column by column: `H_ij ≈ (g_i(z + h e_j) −
/// g_i(z − h e_j)) / 2h`. Not symmetrised, so that its symmetry can be checked.
pub fn fd_hessian(energy: &TotalEnergy, z: &[f64], h: f64) -> DMatrix<f64> {
    let n = energy.dim();
    let mut m = DMatrix::zeros(n, n);
    let mut zp = z.to_vec();
    for j in 0..n {
        zp[j] = z[j] + h;
        let gp = gradient(energy, &zp);
        zp[j] = z[j] - h;
        let gm = gradient(energy, &zp);
        zp[j] = z[j];
        for i in 0..n {
            m[(i, j)] = (gp[i] - gm[i]) / (2.0 * h);
        }
    }
    m
}

/// Central finite differences of the value: `∂I/∂z_j ≈ (I(z + h e_j) − I(z − h e_j)) / 2h`.
pub fn fd_gradient(energy: &TotalEnergy, z: &[f64], h: f64) -> Vec<f64> {
    let mut zp = z.to_vec();
    (0..z.len())
        .map(|j| {
            zp[j] = z[j] + h;
            let fp = energy.value(&zp);
            zp[j] = z[j] - h;
            let fm = energy.value(&zp);
            zp[j] = z[j];
            (fp - fm) / (2.0 * h)
        })
        .collect()
}

/// The twine law written out by hand from the paper's (2.7), independent of `TwineLaw`'s
/// Horner evaluations: `T(t) = Σ k_p (t − 1)_+^p`.
pub fn hand_tension(k: &[f64], t: f64) -> f64 {
    let s = (t - 1.0).max(0.0);
    k.iter()
        .enumerate()
        .map(|(p, kp)| kp * s.powi(p as i32 + 1))
        .sum()
}

/// `W''(t) = Σ p k_p (t − 1)^(p−1)` for a taut twine, by hand.
pub fn hand_stiffness(k: &[f64], t: f64) -> f64 {
    let s = (t - 1.0).max(0.0);
    k.iter()
        .enumerate()
        .map(|(p, kp)| (p as f64 + 1.0) * kp * s.powi(p as i32))
        .sum()
}

/// The stretch at which the hand-written tension equals `force` (N > 0), by bisection on
/// [1, 2] (the laws of the tests are increasing there) down to adjacent floating-point values.
pub fn stretch_by_bisection(k: &[f64], force: f64) -> f64 {
    let (mut lo, mut hi) = (1.0_f64, 2.0_f64);
    assert!(
        hand_tension(k, hi) > force,
        "bracket too small for {force} N"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if hand_tension(k, mid) < force {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Newton to `tolerance` (N) from `z` (updated), recording the residual of each iteration.
pub fn run_newton(
    energy: &TotalEnergy,
    z: &mut [f64],
    tolerance: f64,
    max_iterations: usize,
) -> (Report, Vec<f64>) {
    let mut problem = EnergyProblem(energy);
    let mut newton = Newton::new(&problem).expect("symbolic analysis of the Hessian pattern");
    let params = NewtonParams {
        tolerance,
        max_iterations,
        ..Default::default()
    };
    let mut residuals = Vec::new();
    let report = newton.minimise(&mut problem, z, &params, |p: Progress| {
        residuals.push(p.residual)
    });
    (report, residuals)
}

/// PR-CG to `tolerance` (N) from `z` (updated).
pub fn run_cg(
    energy: &TotalEnergy,
    z: &mut [f64],
    tolerance: f64,
    max_iterations: usize,
) -> Report {
    let mut problem = EnergyProblem(energy);
    let mut cg = ConjugateGradient::new(problem.dim());
    let params = ConjugateGradientParams {
        tolerance,
        max_iterations,
        ..Default::default()
    };
    cg.minimise(&mut problem, z, &params, |_| {})
}

/// A small cod-end: 16 meshes around, 8 long, 5 cm mesh side. It reaches a circle of radius
/// `N l0 / π ≈ 0.255 m`; the openings used with it stay well inside.
pub fn small_spec() -> CodendSpec {
    CodendSpec {
        meshes_around: 16,
        meshes_along: 8,
        mesh_side: 0.05,
    }
}

/// A scene on the small cod-end with the paper's law and loads at 1 m/s.
pub fn small_scene_config(opening: Opening) -> SceneConfig {
    SceneConfig {
        net: NetSource::Codend(small_spec()),
        opening,
        ..Default::default()
    }
}

/// The small cod-end at its initial cone, with the energy of the paper's law and the paper's
/// loads at `flow`, referenced at the cone (z = 0 is the cone).
pub fn small_codend_energy(opening: Opening, slack: SlackStiffness) -> (Codend, TotalEnergy) {
    let codend = Codend::new(small_spec(), opening).expect("small cod-end builds");
    let energy = codend_energy(&codend, &LoadModel::paper(), Vector3::x(), slack);
    (codend, energy)
}

/// The energy of a generated cod-end under a load model, referenced at its initial nodes.
pub fn codend_energy(
    codend: &Codend,
    loads: &LoadModel,
    flow: Vector3<f64>,
    slack: SlackStiffness,
) -> TotalEnergy {
    let net = &codend.net;
    let radial: Vec<_> = (0..net.nodes.len())
        .map(|i| codend.radial_direction(i))
        .collect();
    let mut per_node = vec![Vector3::zeros(); net.nodes.len()];
    loads.nodal_loads(net, &radial, flow, &mut per_node);
    let mut energy = TotalEnergy::new(net, TwineLaw::paper(), slack);
    energy.set_loads(&per_node);
    energy
}

/// Positions of all nodes for unknowns `z`.
pub fn positions_of(energy: &TotalEnergy, z: &[f64]) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    energy.positions(z, &mut out);
    out
}

/// Largest distance between corresponding knots of two shapes, m.
pub fn largest_gap(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// Smallest eigenvalue of a dense symmetric matrix.
pub fn smallest_eigenvalue(m: &DMatrix<f64>) -> f64 {
    m.clone()
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

/// The net's twine stretches for `positions`.
pub fn stretches(net: &Net, positions: &[Vector3<f64>]) -> Vec<f64> {
    net.twines
        .iter()
        .map(|t| (positions[t.b] - positions[t.a]).norm() / t.rest_length)
        .collect()
}

/// The independent solver's equilibria (`../shared/reference/paper-scenes.json` beside the
/// crate), or None with a printed note when the file is absent.
pub fn reference_scenes() -> Option<serde_json::Value> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/paper-scenes.json");
    match std::fs::read_to_string(&path) {
        Ok(text) => Some(serde_json::from_str(&text).expect("reference file is valid JSON")),
        Err(e) => {
            eprintln!(
                "note: reference file {} not readable ({e}); reference check skipped",
                path.display()
            );
            None
        }
    }
}

/// A JSON array of three numbers as a vector.
pub fn json_vector(v: &serde_json::Value) -> Vector3<f64> {
    let a = v.as_array().expect("array of 3 numbers");
    Vector3::new(
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    )
}
