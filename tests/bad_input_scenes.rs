//! Bad input to a scene that exists and to what the library reads returns a clear error — the
//! right variant, a message that names the bad value — and never panics: `Scene::update`, which
//! must also leave the scene exactly as it was, saved states that do not fit or hold non-finite
//! positions, solvers on non-finite energies, and garbage net and scene files. Nets, cod-ends,
//! openings, laws, loads and new scenes: `tests/bad_input.rs`.

mod common;
#[path = "bad_input/support.rs"]
mod support;

use codend::model::{SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Net, NetError, NetFile, Opening};
use codend::scene::{Inputs, NetSource, Scene, SceneConfig, SceneError, SceneState, StateError};
use codend::solver::Termination;
use nalgebra::Vector3;
use support::{assert_names, no_panic, small_spec, triangle};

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
