//! Derivatives of the outputs with respect to the inputs (issue 11): every entry of
//! `d outputs / d inputs` against central differences of converged solves, for dead loads,
//! Morison drag and the catch, axial and yawed flows, every mesh family with mesh-opening
//! stiffness; and the identities a wrong derivative
//! cannot satisfy: the symmetry of the axisymmetric circle, and the U² law of the dead-load
//! drag. The six columns' lockstep solve against each direction solved alone, and the same
//! bits after a restore.

use codend::model::LoadModel;
use codend::net::{CodendSpec, MeshType, Opening};
use codend::scene::{
    CatchSettings, Inputs, NetSource, Scene, SceneConfig, Sensitivities, ShapeChange,
};
use nalgebra::Vector3;

fn config(opening: Opening, loads: LoadModel, blocked_meshes: f64, flow: [f64; 3]) -> SceneConfig {
    let mut c = SceneConfig {
        net: NetSource::Codend(CodendSpec {
            meshes_around: 20,
            meshes_along: 10,
            mesh_side: 0.1,
        }),
        opening,
        loads,
        flow,
        catch: CatchSettings {
            blocked_meshes,
            ..Default::default()
        },
        ..Default::default()
    };
    c.solver.tolerance = 1e-10;
    c
}

fn outputs(scene: &Scene) -> [f64; 12] {
    let o = scene.outputs();
    [
        o.codend.x,
        o.codend.y,
        o.codend.z,
        o.opening_force.x,
        o.opening_force.y,
        o.opening_force.z,
        o.max_stretch,
        o.max_tension,
        o.length,
        o.max_radius,
        o.catch_front_radius,
        o.energy,
    ]
}

fn shifted(p: &Inputs, d: &Inputs, s: f64) -> Inputs {
    Inputs {
        flow: p.flow + d.flow * s,
        opening_a: p.opening_a + d.opening_a * s,
        opening_b: p.opening_b + d.opening_b * s,
        blocked_meshes: p.blocked_meshes + d.blocked_meshes * s,
    }
}

/// The shape outputs: each knot row's x, radius and opening angle, then the catch front's
/// opening angle; whether each is an angle.
fn shape_outputs(scene: &Scene) -> Vec<(f64, bool)> {
    let mut v: Vec<(f64, bool)> = scene
        .profile()
        .iter()
        .flat_map(|r| [(r.x, false), (r.radius, false), (r.opening_angle, true)])
        .collect();
    v.push((scene.catch_front_opening_angle(), true));
    v
}

/// The same from a change of the shape outputs.
fn shape_values(change: &ShapeChange) -> Vec<f64> {
    let mut v: Vec<f64> = change
        .profile
        .iter()
        .flat_map(|r| [r.x, r.radius, r.opening_angle])
        .collect();
    v.push(change.catch_front_opening_angle);
    v
}

/// Every entry against `(y(p + h e_j) − y(p − h e_j)) / 2h`, columns `inputs`; the shape
/// outputs (`Scene::shape_change`) too.
fn check(name: &str, config: SceneConfig, inputs: &[usize], h: f64) {
    let mut scene = Scene::new(&config, None).expect("solves");
    let start = scene.inputs();
    let s = scene.sensitivities().expect("sensitivities");
    let shapes: Vec<Vec<f64>> = (0..6)
        .map(|j| shape_values(&scene.shape_change(&Sensitivities::unit(j)).unwrap()))
        .collect();
    let state = scene.state().clone();
    for &j in inputs {
        let d = Sensitivities::unit(j);
        let mut at = |sign: f64| {
            scene.restore(&state).unwrap();
            scene
                .update(shifted(&start, &d, sign * h))
                .expect("shifted solve");
            (outputs(&scene), shape_outputs(&scene))
        };
        let ((plus, shape_plus), (minus, shape_minus)) = (at(1.0), at(-1.0));
        assert_eq!(shapes[j].len(), shape_plus.len(), "{name}: rows");
        for (k, ((&(p, angle), &(m, _)), &exact)) in shape_plus
            .iter()
            .zip(&shape_minus)
            .zip(&shapes[j])
            .enumerate()
        {
            let fd = (p - m) / (2.0 * h);
            // As below; an angle turns by the solves' position error over a twine (l0 =
            // 0.1 m, T90 knot bars 0.02 m): an absolute 5e-4 rad per unit input.
            let floor = if angle { 5e-4 } else { 1e-5 };
            let bound = 1e-4 * exact.abs().max(fd.abs()) + floor;
            assert!(
                (exact - fd).abs() <= bound,
                "{name}: d shape[{k}] (row {}, {}) / d {}: {exact:.6e} vs differences {fd:.6e}",
                k / 3,
                ["x", "radius", "opening angle"][k % 3],
                Sensitivities::INPUTS[j]
            );
        }
        for i in 0..12 {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            let exact = s.matrix[i][j];
            // Central differences: O(h²) truncation plus the solves' own error (residual
            // 1e-10 N over soft stiffnesses ~1e-1 N/m, ~1e-9 m) over 2h, and the outputs'
            // scale: relative 1e-4 or absolute 1e-5 per unit input.
            let bound = 1e-4 * exact.abs().max(fd.abs()) + 1e-5;
            assert!(
                (exact - fd).abs() <= bound,
                "{name}: d {} / d {}: {exact:.6e} vs differences {fd:.6e}",
                Sensitivities::OUTPUTS[i],
                Sensitivities::INPUTS[j]
            );
        }
    }
}

#[test]
fn derivatives_match_central_differences_under_dead_loads() {
    let c = config(
        Opening::Ellipse { a: 0.4, b: 0.3 },
        LoadModel::paper(),
        0.0,
        [1.0, 0.08, 0.02],
    );
    check("paper, yawed", c, &[0, 1, 2, 3, 4], 1e-4);
}

#[test]
fn derivatives_match_central_differences_under_morison_drag_and_the_catch() {
    let m = config(
        Opening::Ellipse { a: 0.4, b: 0.35 },
        LoadModel::morison(),
        0.0,
        // Out of both mirror planes: a mirror twine would tie for the maximum stretch.
        [1.0, 0.04, 0.03],
    );
    check("Morison, yawed", m, &[0, 1, 2, 3, 4], 1e-4);
    // Off the circle's symmetries: its rows of equal stretch would tie for the maximum.
    let c = config(
        Opening::Ellipse { a: 0.4, b: 0.37 },
        LoadModel::morison(),
        2.5,
        [1.0, 0.02, 0.015],
    );
    check("Morison + catch", c, &[0, 1, 3, 5], 1e-4);
}

#[test]
fn derivatives_match_central_differences_in_every_family_with_opening_stiffness() {
    // Issue 14: the tangent's stiffness products and the outputs' changes must carry the
    // mesh-opening stiffness's Hessian, or these differ by its share of the stiffness.
    // T90 without stiffness: with it the full solve of this scene does not converge yet
    // (a known defect of the T90 corners at the knot bars, see the notes).
    // Flows well off the mirror planes: the square's last-row knots would otherwise nearly
    // tie for the net's length (a maximum), which then has no derivative.
    for (mesh, a, k_b, flow) in [
        (MeshType::Diamond, 0.4, 1e-3, [1.0, 0.05, 0.02]),
        (
            MeshType::T90 { knot_side: 0.02 },
            0.4,
            0.0,
            [1.0, 0.05, 0.02],
        ),
        (MeshType::Square, 0.2, 1e-3, [1.0, 0.15, 0.1]),
    ] {
        let mut c = config(
            Opening::Ellipse { a, b: 0.85 * a },
            LoadModel::paper(),
            0.0,
            flow,
        );
        c.mesh = mesh;
        c.opening_stiffness = k_b;
        // T90's ellipse takes a few hundred Newton iterations (slack knot bars).
        c.solver.max_iterations = 1000;
        check(
            &format!("{} with opening stiffness {k_b}", mesh.name()),
            c,
            &[0, 1, 3, 4],
            1e-4,
        );
    }
}

#[test]
fn the_axisymmetric_circle_has_symmetric_derivatives() {
    for loads in [LoadModel::paper(), LoadModel::morison()] {
        let c = config(
            Opening::Ellipse { a: 0.4, b: 0.4 },
            loads,
            0.0,
            [1.0, 0.0, 0.0],
        );
        let mut scene = Scene::new(&c, None).expect("solves");
        let m = scene.sensitivities().expect("sensitivities").matrix;
        let drag = |i: usize, j: usize| m[3 + i][j];
        // Rotating the flow about the axis by 90° maps y to z: the two responses are equal
        // up to the solve's error (1e-10 N over the drag's ~1e2 N/(m/s) scale).
        let scale = drag(1, 1).abs();
        assert!(scale > 0.0);
        assert!((drag(1, 1) - drag(2, 2)).abs() <= 1e-6 * scale, "{m:?}");
        // The mirror planes y = 0 and z = 0 make the cross terms vanish.
        for (i, j) in [(0, 1), (0, 2), (1, 0), (2, 0), (1, 2), (2, 1)] {
            assert!(
                drag(i, j).abs() <= 1e-6 * scale,
                "d drag[{i}] / d flow[{j}] = {}",
                drag(i, j)
            );
        }
        // The cod-end swings with the flow's direction: dy/dUy = dz/dUz.
        assert!((m[1][1] - m[2][2]).abs() <= 1e-6 * m[1][1].abs(), "{m:?}");
    }
}

#[test]
fn the_dead_load_drag_grows_as_the_square_of_the_speed() {
    let c = config(
        Opening::Ellipse { a: 0.4, b: 0.3 },
        LoadModel::paper(),
        0.0,
        [0.9, 0.0, 0.0],
    );
    let mut scene = Scene::new(&c, None).expect("solves");
    let change = scene
        .output_change(&Inputs {
            flow: Vector3::new(1.0, 0.0, 0.0),
            opening_a: 0.0,
            opening_b: 0.0,
            blocked_meshes: 0.0,
        })
        .expect("derivative");
    let drag = scene.outputs().opening_force.x;
    // drag = n D0 (U/U_ref)²: d drag / dU = 2 drag / U. Computed here through the tangent and
    // the twines' stiffness at the opening, so it holds only if the tangent is right; to the
    // equilibrium's own balance (1e-10 N per knot × 400 knots).
    assert!(
        (change.opening_force.x - 2.0 * drag / 0.9).abs() <= 1e-6,
        "{} vs {}",
        change.opening_force.x,
        2.0 * drag / 0.9
    );
}

/// The six columns solved in one lockstep GMRES (`Scene::sensitivities`) against each
/// direction's tangent solved alone (`Scene::tangent`: CG under dead loads, GMRES under loads
/// that follow the net, each to its own stopping point): the cod-end rows agree.
#[test]
fn the_lockstep_tangents_agree_with_one_direction_at_a_time() {
    let cases = [
        (
            "dead loads, axial flow (symmetric half)",
            LoadModel::paper(),
            [1.0, 0.0, 0.0],
            0.0,
        ),
        (
            "Morison, yawed across the plane (whole net)",
            LoadModel::morison(),
            [1.0, 0.04, 0.03],
            0.0,
        ),
        (
            "Morison and catch, in the plane (symmetric half)",
            LoadModel::morison(),
            [1.0, 0.05, 0.0],
            2.5,
        ),
    ];
    for (name, loads, flow, catch) in cases {
        let c = config(Opening::Ellipse { a: 0.4, b: 0.37 }, loads, catch, flow);
        let mut scene = Scene::new(&c, None).expect("solves");
        let s = scene.sensitivities().expect("sensitivities");
        let codend = scene.outputs().codend;
        let node = scene
            .positions()
            .iter()
            .position(|p| *p == codend)
            .expect("the cod-end is a knot");
        for j in 0..6 {
            let alone = scene.tangent(&Sensitivities::unit(j)).expect("tangent")[node];
            let block = Vector3::new(s.matrix[0][j], s.matrix[1][j], s.matrix[2][j]);
            let scale = alone.norm().max(block.norm());
            // Both solves stop at a relative residual of 1e-12; the error of the tangent is
            // that over the Jacobian's conditioning (~1e4 here between stiff twines and soft
            // modes): 1e-7 of the column's scale, or 1e-12 m per unit input when the column
            // vanishes (a mirror plane's cross terms).
            let error = (alone - block).norm();
            eprintln!("{name}: column {j}: |dx| {scale:.3e}, difference {error:.3e}");
            assert!(
                error <= 1e-7 * scale + 1e-12,
                "{name}: d codend / d {}: {block:?} in the block, {alone:?} alone",
                Sensitivities::INPUTS[j]
            );
        }
    }
}

/// The derivatives are a function of the equilibrium alone: after other steps (whose
/// factorisations the scene keeps) and a restore, the same matrix bit for bit, whichever
/// columns are asked first; a combined direction's derivative is the tangent of that
/// direction.
#[test]
fn a_restored_equilibrium_gives_the_same_derivatives_bit_for_bit() {
    for (loads, flow) in [
        (LoadModel::paper(), [1.0, 0.05, 0.0]),
        (LoadModel::morison(), [1.0, 0.04, 0.03]),
    ] {
        let c = config(Opening::Ellipse { a: 0.4, b: 0.35 }, loads, 0.0, flow);
        let mut scene = Scene::new(&c, None).expect("solves");
        let state = scene.state().clone();
        let first = scene.sensitivities().expect("sensitivities");
        let mut on = scene.inputs();
        on.flow.x *= 1.1;
        on.opening_a *= 0.97;
        scene.update(on).expect("step");
        let elsewhere = scene.sensitivities().expect("sensitivities");
        assert_ne!(elsewhere, first);
        scene.restore(&state).unwrap();
        assert_eq!(scene.sensitivities().expect("sensitivities"), first);
        // Asked one input at a time, in another order, from a restore: the same columns (they
        // are solved in fixed groups whatever is asked first).
        scene.restore(&state).unwrap();
        for j in [3, 2, 0, 5, 1, 4] {
            let column = scene
                .output_change(&Sensitivities::unit(j))
                .expect("derivative")
                .values();
            for (i, v) in column.iter().enumerate() {
                assert_eq!(v.to_bits(), first.matrix[i][j].to_bits(), "d {i} / d {j}");
            }
        }
        // A combined direction, against its tangent solved alone.
        let d = Inputs {
            flow: Vector3::new(0.5, -0.25, 0.125),
            opening_a: 0.01,
            opening_b: -0.02,
            blocked_meshes: 0.0,
        };
        let change = scene.output_change(&d).expect("derivative").codend;
        let codend = scene.outputs().codend;
        let node = scene.positions().iter().position(|p| *p == codend).unwrap();
        let alone = scene.tangent(&d).expect("tangent")[node];
        // As in the test above: both solves' relative residual 1e-12 over a conditioning ~1e4.
        assert!(
            (change - alone).norm() <= 1e-7 * alone.norm(),
            "{change:?} vs {alone:?}"
        );
    }
}
