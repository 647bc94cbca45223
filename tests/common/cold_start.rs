//! The cold-start scenes of tests/cold_yaw.rs and tests/opening_mirror.rs: the stress suite's
//! 20×10 net on the 0.8 m circle at a flow of 1 m/s yawed in the x–y plane, solved tightly, and
//! the bounds two equilibria of it are compared with.

use codend::model::LoadModel;
use codend::net::{CodendSpec, Opening};
use codend::scene::{ColdStart, NetSource, SceneConfig, SolverSettings};

/// Tolerance of every solve, N.
pub const TIGHT: f64 = 1e-9;

/// How far two equilibria may be apart, m, under the paper's dead loads: 92 (45°) to 234
/// (90°) of the net's 800 twines are slack there, and a knot held by slack or barely taut
/// twines is held across its load by nothing of first order, so where each solve stops along
/// those soft directions is its own path's: measured 4.9e-9 and 1.1e-8 m, the same at 1e-8
/// and 1e-9 N (not a tolerance effect). Bound: 5× the largest.
pub const SAME_UNDER_DEAD_LOADS: f64 = 5e-8;

/// The same under Morison drag, which turns with the twines and holds those knots: each solve
/// within 1e-9 N, measured 9e-12 m apart. Bound: 10× that.
pub const SAME_UNDER_MORISON: f64 = 1e-10;

/// The scene at `degrees` of yaw, solved to [`TIGHT`] with `cold_start` and the iteration cap.
pub fn config(loads: LoadModel, degrees: f64, cold_start: ColdStart, cap: usize) -> SceneConfig {
    let t = degrees.to_radians();
    SceneConfig {
        net: NetSource::Codend(CodendSpec {
            meshes_around: 20,
            meshes_along: 10,
            mesh_side: 0.25,
        }),
        opening: Opening::Ellipse { a: 0.8, b: 0.8 },
        loads,
        flow: [t.cos(), t.sin(), 0.0],
        solver: SolverSettings {
            tolerance: TIGHT,
            cold_start,
            max_iterations: cap,
            ..Default::default()
        },
        ..Default::default()
    }
}
