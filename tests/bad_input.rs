//! Bad input to the library returns a clear error — the right variant, a message that names the
//! bad value — and never panics: nets (NaN positions, bad rest lengths, missing nodes, empty),
//! cod-end sizes and openings (unreachable, zero, NaN), twine laws, load models, and the flows
//! and solver settings of a new scene. `Scene::update` (which must also leave the scene exactly
//! as it was), saved states, solvers and net and scene files: `tests/bad_input_scenes.rs`;
//! the helpers of both: `bad_input/support.rs`.

mod common;
#[path = "bad_input/support.rs"]
mod support;

use codend::model::{LoadModel, TwineLaw};
use codend::net::{Codend, CodendSpec, Net, NetError, Opening, Twine};
use codend::scene::{Scene, SceneConfig, SceneError};
use nalgebra::Vector3;
use support::{assert_names, no_panic, small_spec, triangle};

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
