//! Physical invariants of equilibria: the opening force balances the applied load (four paper
//! scenes, per-twine drag), the circle is axisymmetric and the ellipse mirror-symmetric, a
//! twine and a chain have the stretch of the law (solved by hand here), the paper equilibria
//! agree with an independent solver, and the net converges under refinement.
//!
//! Error bounds come from the residual: near the minimiser the energy is strongly convex with
//! modulus μ = λ_min(Hessian), so a point with gradient g is within |g|₂/μ of the exact
//! equilibrium. For the paper net μ is estimated by inverse iteration with the library's sparse
//! Cholesky; a further Newton step from the equilibrium estimates the actual error.

mod common;

use codend::model::{LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, Net, NetFile, Opening, Twine};
use codend::scene::{NetSource, Outputs, Scene, SceneConfig};
use codend::solver::SparseCholesky;
use common::{
    gradient, hand_stiffness, hand_tension, json_vector, norm, positions_of, run_newton,
    stretch_by_bisection,
};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Solver tolerance of the paper scenes here, N: small enough that the force-balance bound
/// `n_free · residual` (10,301 free knots) stays below 1e-6 of the 309 N load.
const PAPER_TOL: f64 = 1e-8;

/// Largest nodal residual of the independent reference solutions, N (the file's "about").
const REFERENCE_RESIDUAL: f64 = 2e-10;

const EXACT: SlackStiffness = SlackStiffness {
    axial_fraction: 0.0,
    sideways_fraction: 0.0,
};

/// A solved scene, kept for all tests of this binary (the paper net takes seconds).
struct Solved {
    codend: Codend,
    law: TwineLaw,
    loads: LoadModel,
    positions: Vec<Vector3<f64>>,
    outputs: Outputs,
}

fn solve(config: &SceneConfig) -> Solved {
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

fn paper(name: &str) -> &'static Solved {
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
    fn net(&self) -> &Net {
        &self.codend.net
    }

    fn free_count(&self) -> usize {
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
    fn error_estimate(&self) -> (f64, f64, f64) {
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

    fn slack_count(&self) -> usize {
        common::stretches(self.net(), &self.positions)
            .iter()
            .filter(|&&t| t <= 1.0)
            .count()
    }
}

/// Checks opening force = applied load: exactly `Σ_free g_i = F_opening − F_applied`, so the
/// gap is at most `n_free · residual`; and relative 1e-6 as the issue asks.
fn check_force_balance(s: &Solved, what: &str) {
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
fn check_paper_applied_load(s: &Solved, what: &str) {
    let nf = s.free_count() as f64;
    let expected = Vector3::new(0.03 * nf, 0.0, 0.0);
    // Sums of 10,301 terms of ≤ 0.034 N: rounding ≲ 1e-12 N.
    assert!(
        (s.outputs.applied_load - expected).norm() <= 1e-9,
        "{what}: applied load {:?}, expected {expected:?}",
        s.outputs.applied_load
    );
}

#[test]
fn opening_force_balances_the_load_paper_circle() {
    let s = paper("paper-circle");
    check_paper_applied_load(s, "paper-circle");
    check_force_balance(s, "paper-circle");
}

#[test]
fn opening_force_balances_the_load_paper_ellipse() {
    let s = paper("paper-ellipse");
    check_paper_applied_load(s, "paper-ellipse");
    check_force_balance(s, "paper-ellipse");
}

#[test]
fn opening_force_balances_the_load_paper_square() {
    let s = paper("paper-square");
    check_paper_applied_load(s, "paper-square");
    check_force_balance(s, "paper-square");
}

#[test]
fn opening_force_balances_the_load_paper_four_knots() {
    let s = paper("paper-four-knots");
    // Only four knots are fixed: the other 96 opening knots are free and loaded too.
    assert_eq!(s.free_count(), 10_401 - 4);
    check_paper_applied_load(s, "paper-four-knots");
    check_force_balance(s, "paper-four-knots");
}

#[test]
fn opening_force_balances_per_twine_drag() {
    let mut config = SceneConfig::builtin("paper-circle").expect("built-in");
    config.loads = LoadModel::twine_drag();
    config.solver.tolerance = PAPER_TOL;
    let s = solve(&config);
    // (3.2) by hand: F = ½ f ρ Cd d l0 |U| U per twine, half to each free end; the lift
    // cancels over the circle.
    let per_twine = 0.5 * 0.08 * 1025.0 * 1.8 * 0.004 * 0.05;
    let net = s.net();
    let free_ends: usize = net
        .twines
        .iter()
        .map(|t| (!net.fixed[t.a]) as usize + (!net.fixed[t.b]) as usize)
        .sum();
    let expected = Vector3::new(0.5 * per_twine * free_ends as f64, 0.0, 0.0);
    // Sums of ~4e4 terms of ~7e-3 N: rounding ≲ 1e-12 N.
    assert!(
        (s.outputs.applied_load - expected).norm() <= 1e-9,
        "applied {:?} vs (3.2) {expected:?}",
        s.outputs.applied_load
    );
    check_force_balance(&s, "paper-circle with per-twine drag");
}

/// Asserts every knot of each row at one radius and one x, within `tol` m.
fn check_rows_axisymmetric(codend: &Codend, positions: &[Vector3<f64>], tol: f64, what: &str) {
    let n = codend.spec.meshes_around;
    for r in 0..codend.spec.rows() {
        let row = &positions[r * n..(r + 1) * n];
        let radius = |p: &Vector3<f64>| p.y.hypot(p.z);
        let (rmin, rmax) = row
            .iter()
            .map(radius)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let (xmin, xmax) = row
            .iter()
            .map(|p| p.x)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        assert!(
            rmax - rmin <= tol,
            "{what}: row {r} radii spread {:e} m",
            rmax - rmin
        );
        assert!(
            xmax - xmin <= tol,
            "{what}: row {r} x spread {:e} m",
            xmax - xmin
        );
        // And each knot at its own angle 2πu(r, c).
        for c in 0..n {
            let p = row[c];
            let u = codend.angle[r * n + c];
            let expected = Vector3::new(
                p.x,
                radius(&p) * (2.0 * PI * u).cos(),
                radius(&p) * (2.0 * PI * u).sin(),
            );
            assert!(
                (p - expected).norm() <= tol,
                "{what}: knot ({r}, {c}) off its angle"
            );
        }
    }
    let cod = positions[codend.codend_node];
    assert!(
        cod.y.hypot(cod.z) <= tol,
        "{what}: cod-end off the axis: {cod:?}"
    );
}

#[test]
fn paper_circle_is_axisymmetric() {
    let s = paper("paper-circle");
    // The exact minimiser is unique (all twines taut: strictly convex) and the problem is
    // invariant under the N-fold rotation and the mirrors, so it is axisymmetric. Our point is
    // within one Newton step of it (quadratic convergence), checked to be < 1e-10 m; 1e-9 m,
    // the figure, is then ten times the error: only a symmetry bug can exceed it.
    assert_eq!(s.slack_count(), 0);
    let (_, _, newton_step) = s.error_estimate();
    assert!(
        newton_step < 1e-10,
        "equilibrium error estimate {newton_step:e} m"
    );
    check_rows_axisymmetric(&s.codend, &s.positions, 1e-9, "paper-circle");
    let cod = s.outputs.codend;
    assert!(
        cod.y.abs() <= 1e-9 && cod.z.abs() <= 1e-9,
        "cod-end {cod:?}"
    );
}

#[test]
fn small_circle_from_an_asymmetric_start_is_axisymmetric() {
    // Start from a randomly perturbed cone (no symmetry left) and solve with Newton: the
    // result is within |g|₂/μ of the unique, axisymmetric minimiser.
    let (codend, energy) = common::small_codend_energy(
        Opening::Ellipse { a: 0.12, b: 0.12 },
        SlackStiffness::default(),
    );
    let mut rng = SmallRng::seed_from_u64(42);
    let mut z: Vec<f64> = (0..energy.dim())
        .map(|_| rng.gen_range(-0.005..0.005))
        .collect();
    let (report, _) = run_newton(&energy, &mut z, 1e-10, 300);
    assert!(report.termination.converged(), "{report:?}");
    let x = positions_of(&energy, &z);
    let mut exact = TotalEnergy::new(&codend.net, TwineLaw::paper(), EXACT);
    exact.set_reference(&x);
    let zero = vec![0.0; energy.dim()];
    let mu = common::smallest_eigenvalue(&common::dense_hessian(&exact, &zero));
    assert!(mu > 0.0, "λ_min = {mu}");
    // Distance to the symmetric minimiser ≤ |g|₂/μ (μ/2 as the margin for the Hessian's change
    // over that distance); two knots of a row can differ by twice that.
    let bound = 2.0 * 2.0 * norm(&gradient(&energy, &z)) / mu;
    check_rows_axisymmetric(&codend, &x, bound.max(1e-13), "small circle");
}

/// Id of the mirror image of knot (r, c) under z → −z (u → −u), or y → −y (u → ½ − u).
fn mirror(codend: &Codend, i: usize, flip_y: bool) -> usize {
    if i == codend.codend_node {
        return i;
    }
    let n = codend.spec.meshes_around as i64;
    let (r, c) = ((i as i64) / n, (i as i64) % n);
    // u = (c − r/2)/N; −u ↔ c' = r − c; ½ − u ↔ c' = N/2 + r − c (N even).
    let c2 = if flip_y { n / 2 + r - c } else { r - c };
    (r * n + c2.rem_euclid(n)) as usize
}

#[test]
fn paper_ellipse_is_mirror_symmetric() {
    let s = paper("paper-ellipse");
    assert_eq!(s.codend.spec.meshes_around % 2, 0);
    assert_eq!(s.slack_count(), 0);
    // Same argument as for the circle: unique minimiser, invariant under both mirrors; our
    // point is within one Newton step (< 1e-10 m) of it, so 1e-9 m is ten times the error.
    let (_, _, newton_step) = s.error_estimate();
    assert!(
        newton_step < 1e-10,
        "equilibrium error estimate {newton_step:e} m"
    );
    for (flip_y, what) in [(false, "z → −z"), (true, "y → −y")] {
        for (i, p) in s.positions.iter().enumerate() {
            let q = s.positions[mirror(&s.codend, i, flip_y)];
            let image = if flip_y {
                Vector3::new(p.x, -p.y, p.z)
            } else {
                Vector3::new(p.x, p.y, -p.z)
            };
            assert!(
                (q - image).norm() <= 1e-9,
                "{what}: node {i} at {p:?}, its mirror at {q:?}"
            );
        }
    }
    let cod = s.outputs.codend;
    assert!(
        cod.y.abs() <= 1e-9 && cod.z.abs() <= 1e-9,
        "cod-end {cod:?}"
    );
}

#[test]
fn circle_initial_configuration_is_already_its_equilibrium() {
    // src/scene/initial.rs: the axisymmetric sector solution is "exact for a circular opening
    // under axial flow", solved to 1e-9 N "so that the circle's full solve starts at its
    // answer". Its mapping onto the full net should keep that residual (10× margin for the
    // mapping's rounding).
    for config in [
        common::small_scene_config(Opening::Ellipse { a: 0.12, b: 0.12 }),
        SceneConfig::builtin("paper-circle").expect("built-in"),
    ] {
        let scene = Scene::unsolved(&config, None).expect("builds");
        let r = scene.outputs().residual;
        assert!(
            r <= 1e-8,
            "{:?}: initial residual {r:e} N; the sector solution is not the circle's equilibrium",
            config.net
        );
    }
}

/// Laws of the single-twine and chain tests, N.
fn laws() -> Vec<Vec<f64>> {
    vec![
        vec![2777.0],
        TwineLaw::paper().k,
        vec![1000.0, 2.0e4, 3.0e5, 1.0e6],
    ]
}

#[test]
fn single_twine_has_the_stretch_of_the_law() {
    let mut rng = SmallRng::seed_from_u64(7);
    for k in laws() {
        for force in [0.01, 0.3, 2.0, 50.0, 300.0] {
            let dir = Vector3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
            .normalize();
            let l0 = rng.gen_range(0.01..0.2);
            let origin = Vector3::new(rng.gen_range(-1.0..1.0), 0.3, -0.2);
            let net = Net::new(
                vec![origin, origin + dir * (1.001 * l0)],
                vec![Twine {
                    a: 0,
                    b: 1,
                    rest_length: l0,
                }],
                vec![true, false],
                None,
            )
            .expect("one twine");
            let mut energy =
                TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
            energy.set_loads(&[Vector3::zeros(), dir * force]);
            let tol = 1e-10 * (1.0 + force);
            let mut z = vec![0.0; 3];
            let (report, _) = run_newton(&energy, &mut z, tol, 200);
            assert!(
                report.termination.converged(),
                "{k:?}, {force} N: {report:?}"
            );
            let x = positions_of(&energy, &z);
            let t = (x[1] - x[0]).norm() / l0;
            let expected = stretch_by_bisection(&k, force);
            // Residual r in the tension gives |δt| ≤ r / W''(t); plus rounding of L/l0.
            let allowed = 2.0 * tol / hand_stiffness(&k, expected) + 8.0 * f64::EPSILON;
            assert!(
                (t - expected).abs() <= allowed,
                "law {k:?}, {force} N: stretch {t}, by hand {expected} (±{allowed:e})"
            );
            // The twine stays along the load: sideways stiffness T/L resists any drift.
            let side = ((x[1] - x[0]) - dir * (x[1] - x[0]).dot(&dir)).norm();
            // Plus rounding of ~1 m coordinates (a few ulps).
            assert!(
                side <= tol / (force / (t * l0)) + 1e-14,
                "sideways {side:e} m"
            );
        }
    }
}

/// A straight chain of `loads.len()` twines from a fixed node along `dir`, with rest lengths
/// from `rng`, each free node j (1-based) loaded by `loads[j−1] · dir`.
fn chain(dir: Vector3<f64>, loads: &[f64], rng: &mut SmallRng) -> Net {
    let k = loads.len();
    let rest: Vec<f64> = (0..k).map(|_| rng.gen_range(0.02..0.1)).collect();
    let mut nodes = vec![Vector3::new(0.1, -0.2, 0.3)];
    for l in &rest {
        let last = *nodes.last().unwrap();
        nodes.push(last + dir * (1.001 * l));
    }
    let twines = (0..k)
        .map(|i| Twine {
            a: i,
            b: i + 1,
            rest_length: rest[i],
        })
        .collect();
    let mut fixed = vec![false; k + 1];
    fixed[0] = true;
    let mut per_node = vec![Vector3::zeros()];
    per_node.extend(loads.iter().map(|f| dir * *f));
    Net::new(nodes, twines, fixed, Some(per_node)).expect("a chain")
}

/// Twine i carries the loads beyond it: S_i = Σ_{j > i} F_j, N.
fn carried(loads: &[f64]) -> Vec<f64> {
    (0..loads.len()).map(|i| loads[i..].iter().sum()).collect()
}

fn check_chain(
    net: &Net,
    positions: &[Vector3<f64>],
    k: &[f64],
    loads: &[f64],
    tol: f64,
    what: &str,
) {
    let carried = carried(loads);
    for (i, t) in net.twines.iter().enumerate() {
        let stretch = (positions[t.b] - positions[t.a]).norm() / t.rest_length;
        let expected = stretch_by_bisection(k, carried[i]);
        // Twine i's tension is off by at most the residuals of the nodes beyond it.
        let allowed = (loads.len() as f64) * tol / hand_stiffness(k, expected) + 8.0 * f64::EPSILON;
        assert!(
            (stretch - expected).abs() <= allowed,
            "{what}, twine {i}: stretch {stretch}, by hand {expected} for {} N (±{allowed:e})",
            carried[i]
        );
        assert!((hand_tension(k, expected) - carried[i]).abs() <= 1e-9 * carried[i]);
    }
}

#[test]
fn chain_under_an_end_load_has_one_stretch() {
    let mut rng = SmallRng::seed_from_u64(8);
    for k in laws() {
        let dir = Vector3::new(0.3, -0.5, 0.8).normalize();
        let mut loads = vec![0.0; 9];
        loads[8] = 4.0;
        let net = chain(dir, &loads, &mut rng);
        let mut energy =
            TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
        energy.set_loads(net.loads.as_ref().unwrap());
        let tol = 1e-10;
        let mut z = vec![0.0; energy.dim()];
        let (report, _) = run_newton(&energy, &mut z, tol, 200);
        assert!(report.termination.converged(), "{report:?}");
        check_chain(
            &net,
            &positions_of(&energy, &z),
            &k,
            &loads,
            tol,
            "end-loaded chain",
        );
    }
}

#[test]
fn chain_with_loads_on_every_knot_carries_the_loads_beyond() {
    let mut rng = SmallRng::seed_from_u64(9);
    for k in laws() {
        let dir = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), 1.0).normalize();
        let loads: Vec<f64> = (0..12).map(|_| rng.gen_range(0.1..5.0)).collect();
        let net = chain(dir, &loads, &mut rng);
        // Directly on the energy…
        let mut energy =
            TotalEnergy::new(&net, TwineLaw { k: k.clone() }, SlackStiffness::default());
        energy.set_loads(net.loads.as_ref().unwrap());
        let tol = 1e-10;
        let mut z = vec![0.0; energy.dim()];
        let (report, _) = run_newton(&energy, &mut z, tol, 200);
        assert!(report.termination.converged(), "{report:?}");
        check_chain(
            &net,
            &positions_of(&energy, &z),
            &k,
            &loads,
            tol,
            "loaded chain",
        );

        // …and through a scene with the chain as an inline net file, no flow.
        let config = SceneConfig {
            net: NetSource::Inline(NetFile::from_net(&net)),
            law: TwineLaw { k: k.clone() },
            flow: [0.0, 0.0, 0.0],
            solver: codend::scene::SolverSettings {
                tolerance: tol,
                ..Default::default()
            },
            ..Default::default()
        };
        let scene = Scene::new(&config, None).expect("chain scene solves");
        check_chain(
            &net,
            scene.positions(),
            &k,
            &loads,
            tol,
            "loaded chain scene",
        );
        let o = scene.outputs();
        let total: f64 = loads.iter().sum();
        let expected_stretch = stretch_by_bisection(&k, total);
        let allowed =
            loads.len() as f64 * tol / hand_stiffness(&k, expected_stretch) + 8.0 * f64::EPSILON;
        assert!((o.max_stretch - expected_stretch).abs() <= allowed, "{o:?}");
        // Tension of the first twine = all loads, up to the residuals of the knots beyond.
        assert!(
            (o.max_tension - total).abs() <= loads.len() as f64 * tol + 1e-12,
            "{o:?}"
        );
        assert!(
            (o.applied_load - dir * total).norm() <= 1e-12 * total,
            "{o:?}"
        );
        assert!(
            (o.opening_force - dir * total).norm() <= loads.len() as f64 * tol + 1e-12,
            "{o:?}"
        );
        assert_eq!(o.slack_twines, 0);
    }
}

#[test]
fn paper_equilibria_agree_with_the_independent_reference() {
    let Some(reference) = common::reference_scenes() else {
        return;
    };
    for name in ["paper-circle", "paper-ellipse"] {
        let r = &reference[name];
        let s = paper(name);
        let o = &s.outputs;
        assert_eq!(
            r["nodes"].as_u64(),
            Some(s.net().nodes.len() as u64),
            "{name}"
        );
        assert_eq!(
            r["twines"].as_u64(),
            Some(s.net().twines.len() as u64),
            "{name}"
        );
        assert_eq!(
            r["free_nodes"].as_u64(),
            Some(s.free_count() as u64),
            "{name}"
        );
        assert_eq!(
            r["slack_twines"].as_u64(),
            Some(o.slack_twines as u64),
            "{name}"
        );

        // Position error bounds: ours |g|₂/μ; the reference's residual < 2e-10 N per node
        // gives |g|₂ ≤ √n_free · 2e-10 N. μ from inverse iteration, halved as a margin for its
        // convergence and for the Hessian's change between the two points.
        let (g2, mu, _) = s.error_estimate();
        assert!(mu > 0.0);
        let nf = s.free_count() as f64;
        let position_tol = 2.0 * (g2 + nf.sqrt() * REFERENCE_RESIDUAL) / mu;
        let codend = json_vector(&r["codend"]);
        eprintln!(
            "{name}: |g|₂ = {g2:e} N, μ = {mu:e} N/m, position tol {position_tol:e} m, \
             cod-end gap {:e} m",
            (o.codend - codend).norm()
        );
        assert!(
            (o.codend - codend).norm() <= position_tol,
            "{name}: cod-end {:?} vs reference {codend:?} (tol {position_tol:e} m)",
            o.codend
        );
        // A twine's length moves by at most twice the largest node move.
        let l0 = s.codend.spec.mesh_side;
        let stretch_tol = 2.0 * position_tol / l0;
        let max_stretch = r["max_stretch"].as_f64().unwrap();
        assert!(
            (o.max_stretch - max_stretch).abs() <= stretch_tol,
            "{name}: max stretch {} vs reference {max_stretch} (tol {stretch_tol:e})",
            o.max_stretch
        );
        let tension_tol = hand_stiffness(&s.law.k, o.max_stretch) * stretch_tol;
        let max_tension = r["max_tension"].as_f64().unwrap();
        assert!(
            (o.max_tension - max_tension).abs() <= tension_tol,
            "{name}: max tension {} vs reference {max_tension} (tol {tension_tol:e} N)",
            o.max_tension
        );
        // Both opening forces equal their applied loads within n_free · residual.
        let force = json_vector(&r["opening_force"]);
        let force_tol = nf * (o.residual + REFERENCE_RESIDUAL) + 1e-9;
        assert!(
            (o.opening_force - force).norm() <= force_tol,
            "{name}: opening force {:?} vs reference {force:?} (tol {force_tol:e} N)",
            o.opening_force
        );
    }
}

/// The same physical net at refinement level `f`: meshes 2× finer per level (N·f around,
/// M·f along, l0/f), so the same circumference and length of netting; twine stiffness k/f
/// (f times more twines share a cut, each carrying 1/f of the membrane tension at the same
/// strain); the same total drag and lift spread over the free knots.
fn refined(f: usize) -> SceneConfig {
    let spec = CodendSpec {
        meshes_around: 16 * f,
        meshes_along: 8 * f,
        mesh_side: 0.05 / f as f64,
    };
    let free_knots = ((2 * spec.meshes_along - 1) * spec.meshes_around + 1) as f64;
    let (total_drag, total_lift) = (7.0, 4.0);
    let mut config = SceneConfig {
        net: NetSource::Codend(spec),
        opening: Opening::Ellipse { a: 0.12, b: 0.12 },
        law: TwineLaw {
            k: TwineLaw::paper().k.iter().map(|k| k / f as f64).collect(),
        },
        loads: LoadModel::Paper {
            drag_per_knot: total_drag / free_knots,
            lift_per_knot: total_lift / free_knots,
            reference_speed: 1.0,
        },
        ..Default::default()
    };
    config.solver.tolerance = 1e-9;
    config
}

#[test]
fn codend_position_converges_under_refinement() {
    let x: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&f| solve(&refined(f)).outputs.codend.x)
        .collect();
    let (d1, d2) = ((x[1] - x[0]).abs(), (x[2] - x[1]).abs());
    // Lumped knot loads and the point closure at the cod-end node are O(l0) effects: the
    // differences should shrink by ~2 per halving. Observed order log2(d1/d2) in [0.5, 2].
    let order = (d1 / d2).log2();
    eprintln!("cod-end x at N = 16, 32, 64: {x:?}; order {order:.2}");
    assert!(
        (0.5..=2.0).contains(&order),
        "cod-end x {x:?}: differences {d1:e}, {d2:e}, order {order}"
    );
    // And the finest change is below one (finest-but-one) mesh side: an O(l0) error with a
    // constant of order one.
    assert!(d2 <= 0.05 / 2.0, "cod-end x {x:?}");
}
