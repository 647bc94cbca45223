//! The small symmetric scenes of the mirror tests (tests/symmetry.rs: the half net;
//! tests/quarter.rs: the quarter): the small cod-end on an ellipse, solved tightly on the
//! reduced net where it may and on the whole net, and the bounds they are compared with.

use codend::model::{LoadModel, SlackStiffness};
use codend::net::Opening;
use codend::scene::{CatchSettings, NetSource, Scene, SceneConfig, SolverSettings, Symmetry};
use nalgebra::Vector3;

/// Finite-difference step, m: the small net's twines are 5 cm, its displacements here 1 mm.
pub const H: f64 = 1e-6;

/// No slack-twine regularisation: the Hessian is then the exact second derivative.
pub const EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

pub const ELLIPSE: Opening = Opening::Ellipse { a: 0.2, b: 0.14 };

/// Solver tolerance of the scene comparisons, N.
pub const TIGHT: f64 = 1e-9;

/// How far two equilibria solved to `TIGHT` may be apart, m: each within 1e-9 N of the
/// equilibrium, so within 2e-9 N × the compliance of the net's softest mode (the cod-end
/// swinging sideways, of order 1 m/N on the small net under a yawed flow) of each other.
/// Measured: at most 7e-10 m (Morison drag with the catch).
pub const SAME_EQUILIBRIUM: f64 = 2e-9;

/// The small cod-end on `ELLIPSE` under `loads` at `flow` with `blocked` meshes of catch,
/// solved to `TIGHT` with `symmetry`.
pub fn config(
    loads: LoadModel,
    blocked: f64,
    flow: Vector3<f64>,
    symmetry: Symmetry,
) -> SceneConfig {
    SceneConfig {
        net: NetSource::Codend(super::small_spec()),
        opening: ELLIPSE,
        loads,
        flow: flow.into(),
        catch: CatchSettings {
            blocked_meshes: blocked,
            ..Default::default()
        },
        solver: SolverSettings {
            tolerance: TIGHT,
            symmetry,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The same scene solved cold twice: on the part of the net it may use (the default: a half
/// or a quarter) and on the whole net (`Symmetry::Off`).
pub fn reduced_and_whole(loads: LoadModel, blocked: f64, flow: Vector3<f64>) -> (Scene, Scene) {
    let solve = |symmetry| Scene::new(&config(loads, blocked, flow, symmetry), None).unwrap();
    (solve(Symmetry::Auto), solve(Symmetry::Off))
}

/// Steps both scenes to `inputs`; the largest distance between their equilibria, m.
pub fn step_both(reduced: &mut Scene, whole: &mut Scene, inputs: codend::scene::Inputs) -> f64 {
    reduced.update(inputs).unwrap();
    whole.update(inputs).unwrap();
    super::largest_gap(reduced.positions(), whole.positions())
}

/// Checks the energy of a cod-end of `around` × `along` meshes on `ELLIPSE`, folded on the
/// mirrors `of(net)` found, against the whole net's at the same (symmetric) positions: equal
/// value, the folded gradient the fold of the whole net's, and the same largest nodal force.
/// Each twine taut (stretched 1.3× along the axis), a random symmetric displacement of ~1 mm.
pub fn assert_folded_is_whole(
    around: usize,
    along: usize,
    of: impl Fn(&codend::net::Net) -> Vec<codend::net::Mirror>,
) {
    use codend::model::{TotalEnergy, TwineLaw};
    use rand::{Rng, SeedableRng};
    // Meshes wide enough for the ellipse (perimeter ~1.1 m) to be reached: 2 N l0 = 2 m.
    let spec = codend::net::CodendSpec {
        meshes_around: around,
        meshes_along: along,
        mesh_side: 1.0 / around as f64,
    };
    let codend = codend::net::Codend::new(spec, ELLIPSE).unwrap();
    let net = &codend.net;
    let mut folded = TotalEnergy::new(net, TwineLaw::paper(), EXACT);
    let stretched: Vec<_> = net
        .nodes
        .iter()
        .map(|p| Vector3::new(1.3 * p.x, p.y, p.z))
        .collect();
    folded.set_reference(&stretched);
    folded.set_mirrors(&of(net));
    let mut rng = rand::rngs::SmallRng::seed_from_u64(around as u64);
    let z: Vec<f64> = (0..folded.dim())
        .map(|_| rng.gen_range(-1e-3..1e-3))
        .collect();
    let p = super::positions_of(&folded, &z);
    let mut full = TotalEnergy::new(net, TwineLaw::paper(), EXACT);
    full.set_reference(&p);
    let zero = vec![0.0; full.dim()];
    let g_full = super::gradient(&full, &zero);
    let largest = TotalEnergy::max_nodal_force(&g_full);
    let (v_full, v_folded) = (full.value(&zero), folded.value(&z));
    // Sums of the same ~100–1,000 terms in another order: rounding.
    assert!(
        (v_folded - v_full).abs() <= 1e-12 * v_full.abs(),
        "{around}x{along}: value {v_folded} against {v_full}"
    );
    let g_folded = super::gradient(&folded, &z);
    let mut per_node = vec![Vector3::zeros(); p.len()];
    full.scatter(&g_full, &mut per_node);
    let mut expected = vec![0.0; folded.dim()];
    folded.gather(&per_node, 1.0, &mut expected);
    for (j, (a, e)) in g_folded.iter().zip(&expected).enumerate() {
        assert!(
            (a - e).abs() <= 1e-12 * largest,
            "{around}x{along}: folded gradient {j}: {a} against {e}"
        );
    }
    // The stopping measure is the whole net's largest nodal force (rounding as above).
    let measured = folded.nodal_force_measure(&g_folded);
    assert!(
        (measured - largest).abs() <= 1e-12 * largest,
        "{around}x{along}: {measured} against {largest}"
    );
}
