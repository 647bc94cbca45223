//! Bad input to the library returns a clear error — the right variant, a message that names the
//! bad value — and never panics: nets (NaN positions, bad rest lengths, missing nodes, empty),
//! cod-end sizes and openings (unreachable, zero, NaN), twine laws, load models, flows, solver
//! settings, net and scene files, saved states, and `Scene::update`, which must also leave the
//! scene exactly as it was.

mod common;

use codend::model::{LoadModel, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, Net, NetError, NetFile, Opening, Twine};
use codend::scene::{Inputs, NetSource, Scene, SceneConfig, SceneError, SceneState, StateError};
use codend::solver::Termination;
use nalgebra::Vector3;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `f`, turning a panic into a test failure that names the input.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{what}: the library panicked instead of returning an error: {msg}")
        }
    }
}

/// Asserts the error's message contains each fragment.
fn assert_names(message: &str, fragments: &[&str], what: &str) {
    for f in fragments {
        assert!(
            message.contains(f),
            "{what}: message {message:?} does not mention {f:?}"
        );
    }
}

/// Two free knots hanging from a fixed one: a valid little net to spoil.
fn triangle() -> (Vec<Vector3<f64>>, Vec<Twine>, Vec<bool>) {
    let nodes = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, 0.8, 0.0),
    ];
    let twine = |a, b| Twine {
        a,
        b,
        rest_length: 1.0,
    };
    (
        nodes,
        vec![twine(0, 1), twine(1, 2), twine(2, 0)],
        vec![true, false, false],
    )
}

fn small_spec() -> CodendSpec {
    common::small_spec()
}

#[test]
fn the_test_net_itself_is_valid() {
    let (nodes, twines, fixed) = triangle();
    assert!(Net::new(nodes, twines, fixed, None).is_ok());
}

#[test]
fn non_finite_positions_are_refused() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (mut nodes, twines, fixed) = triangle();
        nodes[2].y = bad;
        let e = no_panic("non-finite position", || {
            Net::new(nodes, twines, fixed, None)
        });
        match e {
            Err(e @ NetError::NonFinite(_)) => {
                assert_names(&e.to_string(), &["node 2", &format!("{bad}")], "position")
            }
            other => panic!("position {bad}: expected NonFinite, got {other:?}"),
        }
    }
}

#[test]
fn bad_rest_lengths_are_refused() {
    for bad in [f64::NAN, -0.5, 0.0, -0.0, f64::INFINITY] {
        let (nodes, mut twines, fixed) = triangle();
        twines[1].rest_length = bad;
        let e = no_panic("bad rest length", || Net::new(nodes, twines, fixed, None));
        match e {
            Err(e @ NetError::BadLength { twine: 1, length }) => {
                assert!(length.to_bits() == bad.to_bits() || length == bad, "{e:?}");
                assert_names(
                    &e.to_string(),
                    &["twine 1", &format!("rest length {bad} m")],
                    "rest length",
                );
            }
            other => panic!("rest length {bad}: expected BadLength for twine 1, got {other:?}"),
        }
    }
}

#[test]
fn a_twine_to_a_missing_node_is_refused() {
    for (a, b) in [(1, 3), (7, 0), (usize::MAX, 1)] {
        let (nodes, mut twines, fixed) = triangle();
        twines.push(Twine {
            a,
            b,
            rest_length: 1.0,
        });
        let e = no_panic("missing node", || Net::new(nodes, twines, fixed, None));
        let missing = a.max(b);
        match e {
            Err(
                e @ NetError::MissingNode {
                    twine: 3,
                    node,
                    nodes: 3,
                },
            ) => {
                assert_eq!(node, missing);
                assert_names(
                    &e.to_string(),
                    &["twine 3", &format!("node {missing}"), "3 nodes"],
                    "missing node",
                );
            }
            other => panic!("twine ({a}, {b}): expected MissingNode, got {other:?}"),
        }
    }
}

#[test]
fn empty_and_inconsistent_nets_are_refused() {
    let e = no_panic("empty net", || Net::new(vec![], vec![], vec![], None));
    assert!(matches!(e, Err(NetError::Empty(_))), "{e:?}");
    assert_names(&e.unwrap_err().to_string(), &["no nodes"], "empty net");

    let (nodes, _, fixed) = triangle();
    let e = no_panic("no twines", || Net::new(nodes, vec![], fixed, None));
    assert!(matches!(e, Err(NetError::Empty(_))), "{e:?}");
    assert_names(&e.unwrap_err().to_string(), &["no twines"], "no twines");

    let (nodes, mut twines, fixed) = triangle();
    twines[0].b = twines[0].a;
    let e = no_panic("self twine", || Net::new(nodes, twines, fixed, None));
    assert!(matches!(e, Err(NetError::Inconsistent(_))), "{e:?}");
    assert_names(
        &e.unwrap_err().to_string(),
        &["twine 0", "itself"],
        "self twine",
    );

    let (nodes, twines, _) = triangle();
    let e = no_panic("fixed flags", || Net::new(nodes, twines, vec![true], None));
    assert!(matches!(e, Err(NetError::Inconsistent(_))), "{e:?}");
    assert_names(
        &e.unwrap_err().to_string(),
        &["1 fixed flags", "3 nodes"],
        "flags",
    );

    let (nodes, twines, _) = triangle();
    let e = no_panic("all fixed", || Net::new(nodes, twines, vec![true; 3], None));
    assert!(matches!(e, Err(NetError::Inconsistent(_))), "{e:?}");

    let (nodes, twines, fixed) = triangle();
    let loads = Some(vec![Vector3::zeros(); 2]);
    let e = no_panic("load count", || Net::new(nodes, twines, fixed, loads));
    assert!(matches!(e, Err(NetError::Inconsistent(_))), "{e:?}");
    assert_names(
        &e.unwrap_err().to_string(),
        &["2 loads", "3 nodes"],
        "load count",
    );

    let (nodes, twines, fixed) = triangle();
    let loads = Some(vec![
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::new(0.0, f64::NAN, 0.0),
    ]);
    let e = no_panic("NaN load", || Net::new(nodes, twines, fixed, loads));
    assert!(matches!(e, Err(NetError::NonFinite(_))), "{e:?}");
    assert_names(&e.unwrap_err().to_string(), &["node 2", "NaN"], "NaN load");
}

#[test]
fn bad_codend_sizes_are_refused() {
    let circle = Opening::Ellipse { a: 0.1, b: 0.1 };
    for around in [0, 1, 2] {
        let spec = CodendSpec {
            meshes_around: around,
            ..small_spec()
        };
        let e = no_panic("meshes around", || Codend::new(spec, circle));
        match e {
            Err(e @ NetError::Empty(_)) => {
                assert_names(&e.to_string(), &[&format!("meshes around = {around}")], "N")
            }
            other => panic!("{around} meshes around: expected Empty, got {other:?}"),
        }
    }
    let spec = CodendSpec {
        meshes_along: 0,
        ..small_spec()
    };
    let e = no_panic("meshes along", || Codend::new(spec, circle));
    assert!(matches!(e, Err(NetError::Empty(_))), "{e:?}");
    assert_names(&e.unwrap_err().to_string(), &["meshes along = 0"], "M");

    for side in [0.0, -0.05, f64::NAN, f64::INFINITY] {
        let spec = CodendSpec {
            mesh_side: side,
            ..small_spec()
        };
        let e = no_panic("mesh side", || Codend::new(spec, circle));
        match e {
            Err(e @ NetError::BadLength { .. }) => {
                assert_names(&e.to_string(), &[&format!("{side}")], "mesh side")
            }
            other => panic!("mesh side {side}: expected BadLength, got {other:?}"),
        }
    }

    // Absurd sizes: refused before anything is allocated or multiplied out.
    for (around, along) in [(usize::MAX, 3), (1 << 40, 1 << 40), (100_000, 100_000)] {
        let spec = CodendSpec {
            meshes_around: around,
            meshes_along: along,
            mesh_side: 0.05,
        };
        let e = no_panic("huge net", || Codend::new(spec, circle));
        assert!(
            matches!(e, Err(NetError::Inconsistent(_))),
            "{around} x {along}: {e:?}"
        );
    }
}

#[test]
fn an_opening_the_net_cannot_reach_is_refused() {
    let spec = small_spec();
    let n = spec.meshes_around as f64;
    let l0 = spec.mesh_side;
    // Larger than N l0 / π (the circumference the unstretched meshes span), by 1 %; this is
    // also beyond the polygon limit l0 / sin(π/N) of the zig-zag between adjacent knots.
    let radius = 1.01 * n * l0 / std::f64::consts::PI;
    assert!(radius > l0 / (std::f64::consts::PI / n).sin());
    for opening in [
        Opening::Ellipse {
            a: radius,
            b: radius,
        },
        Opening::Ellipse {
            a: 2.0 * radius,
            b: 0.05,
        },
        Opening::Rectangle {
            a: radius,
            b: radius,
        },
        Opening::FourKnots { a: 3.0, b: 3.0 },
    ] {
        let e = no_panic("unreachable opening", || Codend::new(spec, opening));
        match e {
            Err(e @ NetError::Unreachable { gap, reach, .. }) => {
                assert!(gap > reach, "{e:?}");
                assert_names(
                    &e.to_string(),
                    &[&format!("{gap:.6}"), &format!("{reach:.6}")],
                    "unreachable",
                );
            }
            other => panic!("{opening:?}: expected Unreachable, got {other:?}"),
        }
        // Through a scene too.
        let config = common::small_scene_config(opening);
        let e = no_panic("unreachable scene", || {
            Scene::new(&config, None).map(|_| ())
        });
        assert!(
            matches!(e, Err(SceneError::Net(NetError::Unreachable { .. }))),
            "{opening:?}: {e:?}"
        );
    }
}

#[test]
fn an_opening_between_the_continuum_and_polygon_limits_does_not_panic() {
    // Between N l0/π and l0/sin(π/N) the knots' polygon can be spanned (flat, at stretch 1):
    // the library may accept it or refuse it, but cleanly, and a solve that returns Ok must
    // have converged.
    let spec = small_spec();
    let n = spec.meshes_around as f64;
    let (lo, hi) = (
        n * spec.mesh_side / std::f64::consts::PI,
        spec.mesh_side / (std::f64::consts::PI / n).sin(),
    );
    let radius = 0.5 * (lo + hi);
    let config = common::small_scene_config(Opening::Ellipse {
        a: radius,
        b: radius,
    });
    match no_panic("near-limit opening", || Scene::new(&config, None)) {
        Ok(scene) => assert!(scene.last_report().converged),
        Err(e) => eprintln!("opening of radius {radius} m refused: {e}"),
    }
}

#[test]
fn bad_opening_sizes_are_refused() {
    for (a, b) in [
        (0.0, 0.1),
        (0.1, -0.2),
        (f64::NAN, 0.1),
        (0.1, f64::INFINITY),
    ] {
        for opening in [
            Opening::Ellipse { a, b },
            Opening::Rectangle { a, b },
            Opening::FourKnots { a, b },
        ] {
            let e = no_panic("bad opening", || Codend::new(small_spec(), opening));
            let bad = if !(a.is_finite() && a > 0.0) { a } else { b };
            match e {
                Err(e @ NetError::BadOpening(_)) => {
                    assert_names(&e.to_string(), &[&format!("{bad}")], "opening")
                }
                other => panic!("{opening:?}: expected BadOpening, got {other:?}"),
            }
        }
    }
    // A cod-end cannot change its opening's shape.
    let mut c = Codend::new(small_spec(), Opening::Ellipse { a: 0.1, b: 0.1 }).unwrap();
    let before = c.clone();
    let e = no_panic("shape change", || {
        c.set_opening(Opening::Rectangle { a: 0.1, b: 0.1 })
    });
    assert!(matches!(e, Err(NetError::BadOpening(_))), "{e:?}");
    assert_eq!(c, before, "the cod-end changed on error");
}

#[test]
fn bad_twine_laws_are_refused() {
    let cases: Vec<(Vec<f64>, Vec<&str>)> = vec![
        (vec![], vec!["no coefficients"]),
        (vec![f64::NAN], vec!["k1", "NaN"]),
        (vec![2777.0, f64::NAN, 1.0], vec!["k2", "NaN"]),
        (vec![2777.0, 1.0, f64::INFINITY], vec!["k3", "inf"]),
        (vec![0.0, 100.0], vec!["k1 = 0"]),
        (vec![-5.0], vec!["k1 = -5"]),
        // Tension falls without bound: W'' = 100 − 2e4 s < 0 beyond 0.5 % strain.
        (vec![100.0, -1.0e4], vec!["k2 = -10000"]),
        // Softens in between: W'' = 100 − 4000 s + 3000 s² < 0 for s in (0.026, 1.31).
        (vec![100.0, -2000.0, 1000.0], vec!["W''"]),
    ];
    for (k, fragments) in cases {
        let law = TwineLaw { k: k.clone() };
        let e = no_panic("bad law", || law.validate());
        let e = e.expect_err(&format!("law {k:?} accepted"));
        assert_names(&e.to_string(), &fragments, &format!("law {k:?}"));
        // Through a scene.
        let config = SceneConfig {
            law: TwineLaw { k: k.clone() },
            ..common::small_scene_config(Opening::Ellipse { a: 0.1, b: 0.1 })
        };
        let e = no_panic("bad law scene", || Scene::new(&config, None).map(|_| ()));
        assert!(matches!(e, Err(SceneError::Law(_))), "law {k:?}: {e:?}");
    }
}

#[test]
fn a_law_whose_tension_eventually_falls_is_refused() {
    // T(t) = 2777 s − s³ (s = t − 1) is convex only up to s = 30 and its tension turns negative
    // beyond s ≈ 52.7: the energy is not coercive, so under any dead load the total energy is
    // unbounded below and has no minimiser. `LawError` is documented as refusing a law that
    // would make the energy "non-convex or not coercive".
    let law = TwineLaw {
        k: vec![2777.0, 0.0, -1.0],
    };
    let e = no_panic("non-coercive law", || law.validate());
    assert!(e.is_err(), "law {:?} accepted though T → −∞", law.k);
}

#[test]
fn bad_load_models_are_refused() {
    let cases = [
        (
            LoadModel::Paper {
                drag_per_knot: -0.03,
                lift_per_knot: 0.016,
                reference_speed: 1.0,
            },
            "-0.03",
        ),
        (
            LoadModel::Paper {
                drag_per_knot: 0.03,
                lift_per_knot: f64::NAN,
                reference_speed: 1.0,
            },
            "NaN",
        ),
        (
            LoadModel::Paper {
                drag_per_knot: 0.03,
                lift_per_knot: 0.016,
                reference_speed: 0.0,
            },
            "reference speed = 0",
        ),
        (
            LoadModel::TwineDrag {
                friction_coefficient: 0.08,
                water_density: 1025.0,
                drag_coefficient: 1.8,
                twine_diameter: -0.004,
                lift_per_knot: 0.016,
                reference_speed: 1.0,
            },
            "twine diameter = -0.004",
        ),
    ];
    for (loads, fragment) in cases {
        let config = SceneConfig {
            loads,
            ..common::small_scene_config(Opening::Ellipse { a: 0.1, b: 0.1 })
        };
        let e = no_panic("bad loads", || Scene::new(&config, None).map(|_| ()));
        match e {
            Err(e @ SceneError::Loads(_)) => assert_names(&e.to_string(), &[fragment], "loads"),
            other => panic!("{loads:?}: expected Loads, got {other:?}"),
        }
    }
}

#[test]
fn bad_flow_and_solver_settings_are_refused_by_a_new_scene() {
    for flow in [[f64::NAN, 0.0, 0.0], [1.0, f64::INFINITY, 0.0]] {
        let config = SceneConfig {
            flow,
            ..common::small_scene_config(Opening::Ellipse { a: 0.1, b: 0.1 })
        };
        let e = no_panic("bad flow", || Scene::new(&config, None).map(|_| ()));
        match e {
            Err(e @ SceneError::BadInput(_)) => {
                let bad = if flow[0].is_nan() { "NaN" } else { "inf" };
                assert_names(&e.to_string(), &["flow", bad], "flow")
            }
            other => panic!("flow {flow:?}: expected BadInput, got {other:?}"),
        }
    }
    for tolerance in [0.0, -1e-6, f64::NAN] {
        let mut config = common::small_scene_config(Opening::Ellipse { a: 0.1, b: 0.1 });
        config.solver.tolerance = tolerance;
        let e = no_panic("bad tolerance", || Scene::new(&config, None).map(|_| ()));
        match e {
            Err(e @ SceneError::Config(_)) => assert_names(
                &e.to_string(),
                &["tolerance", &format!("{tolerance}")],
                "tol",
            ),
            other => panic!("tolerance {tolerance}: expected Config, got {other:?}"),
        }
    }
}

/// Everything a scene holds that an error must leave alone.
fn snapshot(scene: &Scene) -> SceneState {
    scene.state().clone()
}

#[test]
fn bad_updates_leave_the_scene_exactly_as_it_was() {
    let config = common::small_scene_config(Opening::Ellipse { a: 0.12, b: 0.12 });
    let mut scene = Scene::new(&config, None).expect("small scene solves");
    let good = scene.inputs();
    let before = snapshot(&scene);
    let spec = small_spec();
    let unreachable = 1.01 * spec.meshes_around as f64 * spec.mesh_side / std::f64::consts::PI;
    let cases: Vec<(Inputs, &str)> = vec![
        (
            Inputs {
                opening_a: 0.0,
                ..good
            },
            "opening a = 0",
        ),
        (
            Inputs {
                opening_b: -0.1,
                ..good
            },
            "opening b = -0.1",
        ),
        (
            Inputs {
                opening_a: f64::NAN,
                ..good
            },
            "opening a = NaN",
        ),
        (
            Inputs {
                opening_b: f64::INFINITY,
                ..good
            },
            "opening b = inf",
        ),
        (
            Inputs {
                flow: Vector3::new(f64::NAN, 0.0, 0.0),
                ..good
            },
            "NaN",
        ),
        (
            Inputs {
                flow: Vector3::new(1.0, 0.0, f64::NEG_INFINITY),
                ..good
            },
            "-inf",
        ),
    ];
    for (inputs, fragment) in cases {
        let e = no_panic("bad update", || scene.update(inputs));
        match e {
            Err(e @ SceneError::BadInput(_)) => assert_names(&e.to_string(), &[fragment], "update"),
            other => panic!("{inputs:?}: expected BadInput, got {other:?}"),
        }
        assert_eq!(snapshot(&scene), before, "{inputs:?} changed the scene");
    }

    // An opening the net cannot reach: a net error, and the scene unchanged.
    let inputs = Inputs {
        opening_a: unreachable,
        opening_b: unreachable,
        ..good
    };
    let e = no_panic("unreachable update", || scene.update(inputs));
    assert!(
        matches!(e, Err(SceneError::Net(NetError::Unreachable { .. }))),
        "{e:?}"
    );
    assert_eq!(
        snapshot(&scene),
        before,
        "unreachable opening changed the scene"
    );

    // A flow so strong that the loads overflow to infinity (finite input, (U/U_ref)² = inf):
    // the solve cannot succeed; it must fail cleanly and leave the scene alone.
    let inputs = Inputs {
        flow: Vector3::new(1e160, 0.0, 0.0),
        ..good
    };
    let e = no_panic("overflowing flow", || scene.update(inputs));
    assert!(e.is_err(), "a flow of 1e160 m/s was 'solved': {e:?}");
    assert_eq!(
        snapshot(&scene),
        before,
        "overflowing flow changed the scene"
    );

    // And the scene still works.
    let inputs = Inputs {
        flow: Vector3::new(1.1, 0.0, 0.0),
        ..good
    };
    let report = scene
        .update(inputs)
        .expect("a good update after the bad ones");
    assert!(report.converged);
    assert_eq!(scene.inputs(), inputs);
}

#[test]
fn states_that_do_not_fit_are_refused() {
    let config = common::small_scene_config(Opening::Ellipse { a: 0.12, b: 0.12 });
    let mut scene = Scene::new(&config, None).expect("small scene solves");
    let nodes = scene.positions().len();
    let bytes = scene.state().to_bytes();
    let before = snapshot(&scene);

    let e = no_panic("garbage bytes", || {
        SceneState::from_bytes(b"garbage", nodes)
    });
    assert!(matches!(e, Err(StateError::Corrupt(_))), "{e:?}");
    let e = no_panic("truncated", || {
        SceneState::from_bytes(&bytes[..bytes.len() - 8], nodes)
    });
    assert!(matches!(e, Err(StateError::Corrupt(_))), "{e:?}");
    let e = no_panic("other net", || SceneState::from_bytes(&bytes, nodes + 1));
    match e {
        Err(e @ StateError::WrongNet { .. }) => assert_names(
            &e.to_string(),
            &[&format!("{nodes}"), &format!("{}", nodes + 1)],
            "wrong net",
        ),
        other => panic!("expected WrongNet, got {other:?}"),
    }
    let mut nan = bytes.clone();
    let last = nan.len() - 8;
    nan[last..].copy_from_slice(&f64::NAN.to_le_bytes());
    let e = no_panic("NaN state", || SceneState::from_bytes(&nan, nodes));
    assert!(matches!(e, Err(StateError::Corrupt(_))), "{e:?}");

    let mut short = before.clone();
    short.positions.pop();
    let e = no_panic("short restore", || scene.restore(&short));
    assert!(matches!(e, Err(StateError::WrongNet { .. })), "{e:?}");
    assert_eq!(snapshot(&scene), before);
}

#[test]
fn restore_refuses_non_finite_positions() {
    // `SceneState` has public fields, so a state can be built by hand: a NaN position must be
    // refused like a NaN in serialised bytes, not installed as the scene's equilibrium.
    let config = common::small_scene_config(Opening::Ellipse { a: 0.12, b: 0.12 });
    let mut scene = Scene::new(&config, None).expect("small scene solves");
    let before = snapshot(&scene);
    let mut bad = before.clone();
    bad.positions[5].x = f64::NAN;
    let e = no_panic("NaN restore", || scene.restore(&bad));
    assert!(e.is_err(), "a state with a NaN position was restored");
    assert_eq!(snapshot(&scene), before, "the scene changed");
}

#[test]
fn solvers_report_non_finite_energies_instead_of_panicking() {
    // TotalEnergy takes positions without a Result: a NaN reference must surface as the
    // solver's NonFinite termination.
    let (nodes, twines, fixed) = triangle();
    let net = Net::new(nodes.clone(), twines, fixed, None).unwrap();
    let mut energy = TotalEnergy::new(&net, TwineLaw::paper(), SlackStiffness::default());
    let mut bad = nodes;
    bad[1].x = f64::NAN;
    energy.set_reference(&bad);
    let mut z = vec![0.0; energy.dim()];
    let (report, _) = no_panic("NaN Newton", || {
        common::run_newton(&energy, &mut z, 1e-6, 10)
    });
    assert_eq!(report.termination, Termination::NonFinite, "{report:?}");
    let mut z = vec![0.0; energy.dim()];
    let report = no_panic("NaN CG", || common::run_cg(&energy, &mut z, 1e-6, 10));
    assert_eq!(report.termination, Termination::NonFinite, "{report:?}");
}

#[test]
fn garbage_net_files_are_refused() {
    let file_errors = [
        "",
        "not json",
        "{",
        "[]",
        "{}",
        r#"{"nodes": [[0,0,0]], "twines": []}"#,
        r#"{"nodes": [[0,0]], "twines": [], "fixed": []}"#,
        r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1]], "fixed": [0]}"#,
        r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,-1,1.0]], "fixed": [0]}"#,
        r#"{"nodes": [[0,0,NaN],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0]}"#,
        r#"{"nodes": [[0,0,1e999],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0]}"#,
        r#"{"nodes": [["a",0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0]}"#,
        r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0], "colour": 1}"#,
    ];
    for text in file_errors {
        let e = no_panic(text, || Net::from_json(text));
        match e {
            Err(e @ NetError::File(_)) => assert_names(&e.to_string(), &["invalid JSON"], text),
            other => panic!("{text:?}: expected a File error, got {other:?}"),
        }
    }
    let valid_json_bad_net = [
        (r#"{"nodes": [], "twines": [], "fixed": []}"#, "no nodes"),
        (
            r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,5,1.0]], "fixed": [0]}"#,
            "node 5",
        ),
        (
            r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,-2.5]], "fixed": [0]}"#,
            "-2.5",
        ),
        (
            r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [9]}"#,
            "fixed node 9",
        ),
        (
            r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0], "loads": [[0,0,0]]}"#,
            "1 loads",
        ),
    ];
    for (text, fragment) in valid_json_bad_net {
        let e = no_panic(text, || Net::from_json(text));
        let e = e.expect_err(text);
        assert!(
            !matches!(e, NetError::File(_)),
            "{text}: parsed JSON reported as {e:?}"
        );
        assert_names(&e.to_string(), &[fragment], text);
    }
    // A missing file names its path.
    let path = std::path::Path::new("/nonexistent/codend-net.json");
    let e = no_panic("missing file", || Net::load(path));
    match e {
        Err(e @ NetError::File(_)) => {
            assert_names(&e.to_string(), &["/nonexistent/codend-net.json"], "load")
        }
        other => panic!("expected File, got {other:?}"),
    }
}

#[test]
fn garbage_scene_files_are_refused() {
    for (text, fragment) in [
        ("not json", "invalid scene JSON"),
        (r#"{"solvr": {}}"#, "solvr"),
        (
            r#"{"opening": {"shape": "triangle", "a": 1, "b": 1}}"#,
            "triangle",
        ),
        (r#"{"flow": [1, 0]}"#, "invalid scene JSON"),
        (r#"{"solver": {"method": "bfgs"}}"#, "bfgs"),
    ] {
        let e = no_panic(text, || SceneConfig::from_json(text));
        let e = e.expect_err(text);
        assert_names(&e, &[fragment], text);
    }
    // A scene whose inline net is bad, and one whose net file is missing.
    let (nodes, mut twines, fixed) = triangle();
    twines[0].b = 17;
    let file = NetFile {
        nodes: nodes.iter().map(|p| [p.x, p.y, p.z]).collect(),
        twines: twines.iter().map(|t| (t.a, t.b, t.rest_length)).collect(),
        fixed: (0..3).filter(|&i| fixed[i]).collect(),
        loads: None,
    };
    let config = SceneConfig {
        net: NetSource::Inline(file),
        ..Default::default()
    };
    let e = no_panic("bad inline net", || Scene::new(&config, None).map(|_| ()));
    assert!(
        matches!(
            e,
            Err(SceneError::Net(NetError::MissingNode { node: 17, .. }))
        ),
        "{e:?}"
    );
    let config = SceneConfig {
        net: NetSource::File {
            file: "no-such-net.json".into(),
        },
        ..Default::default()
    };
    let base = std::path::Path::new("/nonexistent-dir");
    let e = no_panic("missing net file", || {
        Scene::new(&config, Some(base)).map(|_| ())
    });
    match e {
        Err(SceneError::Net(e @ NetError::File(_))) => assert_names(
            &e.to_string(),
            &["/nonexistent-dir/no-such-net.json"],
            "net file",
        ),
        other => panic!("expected a net file error, got {other:?}"),
    }
}
