//! The scene file format through the command line (issue 14): every object refuses a field it
//! does not know, naming the field and the accepted ones, and the command fails; the documented
//! defaults apply (`{"loads": {"model": "morison"}}` needs no coefficient); a field that names
//! a mesh family is not ignored; the JSON has the per-row `profile`.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

/// A file in the system temp directory, unique to this process and test.
fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("codend-scene-{}-{name}", std::process::id()));
    std::fs::write(&path, text).expect("temp file written");
    path
}

fn codend(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_codend"))
        .args(args)
        .output()
        .expect("the codend binary runs")
}

/// Solves the scene `text` with `--json`: the command's output.
fn solve_json(name: &str, text: &str) -> Output {
    let path = temp_file(&format!("{name}.json"), text);
    let out = codend(&["solve", path.to_str().unwrap(), "--json"]);
    std::fs::remove_file(&path).ok();
    out
}

/// A small net everything below solves in milliseconds: 8 meshes around, 4 along, 0.05 m.
const SMALL: &str = r#""meshes_around": 8, "meshes_along": 4, "mesh_side": 0.05"#;
/// An opening the small net of every family reaches (square: N l0 / 2π = 0.064 m).
const OPENING: &str = r#""opening": {"shape": "ellipse", "a": 0.05, "b": 0.05}"#;

#[test]
fn every_object_of_the_scene_format_refuses_an_unknown_field() {
    let net_file = temp_file(
        "net-with-extra.json",
        r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0], "colour": 3}"#,
    );
    let net_file_ok = temp_file(
        "net.json",
        r#"{"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0]}"#,
    );
    let file_scene = |extra: &str| {
        format!(
            r#"{{"net": {{"file": {:?}{extra}}}}}"#,
            net_file_ok.to_str().unwrap()
        )
    };
    // (object, scene text with an unknown field in it, the unknown field, an accepted field the
    // message must name).
    let cases: Vec<(&str, String, &str, &str)> = vec![
        ("scene", r#"{"nets": {}}"#.into(), "nets", "opening"),
        (
            "net (generated)",
            format!(r#"{{"net": {{{SMALL}, "meshtype": "t90"}}}}"#),
            "meshtype",
            "meshes_around",
        ),
        (
            "net (a file)",
            file_scene(r#", "mesh": "t90""#),
            "mesh",
            "file",
        ),
        (
            "net (inline)",
            r#"{"net": {"nodes": [[0,0,0],[1,0,0]], "twines": [[0,1,1.0]], "fixed": [0], "mass": 1}}"#
                .into(),
            "mass",
            "twines",
        ),
        (
            "the net file on disk",
            format!(
                r#"{{"net": {{"file": {:?}}}}}"#,
                net_file.to_str().unwrap()
            ),
            "colour",
            "nodes",
        ),
        (
            "opening",
            r#"{"opening": {"shape": "ellipse", "radius": 0.5}}"#.into(),
            "radius",
            "shape",
        ),
        (
            "law",
            r#"{"law": {"k": [2777], "kb": 0.001}}"#.into(),
            "kb",
            "opening_stiffness",
        ),
        (
            "loads (paper)",
            r#"{"loads": {"model": "paper", "drag": 0.03}}"#.into(),
            "drag",
            "drag_per_knot",
        ),
        (
            "loads (twine-drag)",
            r#"{"loads": {"model": "twine-drag", "drag_per_knot": 0.03}}"#.into(),
            "drag_per_knot",
            "friction_coefficient",
        ),
        (
            "loads (morison)",
            r#"{"loads": {"model": "morison", "density": 1025}}"#.into(),
            "density",
            "water_density",
        ),
        (
            "catch",
            r#"{"catch": {"meshes": 3}}"#.into(),
            "meshes",
            "blocked_meshes",
        ),
        (
            "solver",
            r#"{"solver": {"tol": 1e-9}}"#.into(),
            "tol",
            "tolerance",
        ),
    ];
    for (what, text, unknown, accepted) in cases {
        let out = solve_json(&format!("unknown-{}", unknown), &text);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{what}: {text} was accepted");
        assert!(
            stderr.contains(&format!("`{unknown}`")),
            "{what}: the message does not name `{unknown}`: {stderr}"
        );
        assert!(
            stderr.contains(&format!("`{accepted}`")),
            "{what}: the message does not name the accepted `{accepted}`: {stderr}"
        );
        assert!(out.stdout.is_empty(), "{what}: printed a result");
    }
    std::fs::remove_file(&net_file).ok();
    std::fs::remove_file(&net_file_ok).ok();
}

#[test]
fn a_knot_side_is_refused_outside_t90() {
    let out = solve_json(
        "knot-side-diamond",
        &format!(r#"{{"net": {{{SMALL}, "knot_side": 0.01}}, {OPENING}}}"#),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("knot_side"));
}

fn parsed(out: &Output, what: &str) -> Value {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{what}: not JSON: {e}"))
}

#[test]
fn the_documented_defaults_apply() {
    // README: Morison drag with its coefficients' defaults needs only its name.
    let out = solve_json(
        "morison-defaults",
        &format!(r#"{{"net": {{{SMALL}}}, {OPENING}, "loads": {{"model": "morison"}}}}"#),
    );
    let v = parsed(&out, "morison with defaults");
    assert_eq!(v["converged"], true);
    // Every field of every object has its default: `{}` is the paper circle (README).
    let out = solve_json("empty", "{}");
    let v = parsed(&out, "{}");
    assert_eq!(v["nodes"], 10_401, "the paper net: 2MN + 1 knots");
    assert_eq!(v["mesh"], "diamond");
}

#[test]
fn the_mesh_field_chooses_the_family_and_the_json_has_the_profile() {
    let (n, m) = (8u64, 4u64);
    // README's counts: diamond 2MN + 1 knots in 2M rows, T90 4MN + 1 in 2M rows, square
    // MN + 1 in M rows.
    for (mesh, nodes, rows) in [
        ("diamond", 2 * m * n + 1, 2 * m),
        ("t90", 4 * m * n + 1, 2 * m),
        ("square", m * n + 1, m),
    ] {
        let out = solve_json(
            &format!("family-{mesh}"),
            &format!(r#"{{"net": {{"mesh": "{mesh}", {SMALL}}}, {OPENING}}}"#),
        );
        let v = parsed(&out, mesh);
        assert_eq!(v["mesh"], mesh);
        assert_eq!(v["nodes"], nodes, "{mesh}");
        let profile = &v["profile"];
        for key in ["x", "radius", "opening_angle"] {
            let a = profile[key].as_array().expect("an array");
            assert_eq!(a.len() as u64, rows, "{mesh}: profile.{key}");
        }
        // Row 0 is held on the opening circle of radius 0.05 m at x = 0 (exact up to the
        // rounding of cos/sin).
        let radius0 = profile["radius"][0].as_f64().unwrap();
        assert!((radius0 - 0.05).abs() < 1e-12, "{mesh}: {radius0}");
        assert_eq!(profile["x"][0].as_f64().unwrap(), 0.0, "{mesh}");
        // The net runs downstream: every row behind the opening is further along x.
        let x: Vec<f64> = profile["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(x.windows(2).all(|w| w[1] > w[0]), "{mesh}: {x:?}");
        // Opening angles are angles between twines (diamond, square: 0 to π) or twice a
        // twine's angle to the axis less π (T90: the bars may tilt past it, down to −π).
        let lowest = if mesh == "t90" {
            -std::f64::consts::PI
        } else {
            0.0
        };
        for a in profile["opening_angle"].as_array().unwrap() {
            let a = a.as_f64().unwrap();
            assert!((lowest..=std::f64::consts::PI).contains(&a), "{mesh}: {a}");
        }
    }
}

#[test]
fn the_pictures_can_be_coloured_by_the_opening_angle() {
    let dir = std::env::temp_dir().join(format!("codend-colour-{}", std::process::id()));
    let path = temp_file(
        "colour.json",
        &format!(r#"{{"net": {{"mesh": "t90", {SMALL}}}, {OPENING}}}"#),
    );
    let out = codend(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--colour",
        "opening-angle",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
    for suffix in ["-side.png", "-front.png"] {
        let png = std::fs::read(dir.join(format!("{stem}{suffix}"))).expect("picture written");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    let bad = codend(&["solve", path.to_str().unwrap(), "--colour", "tension"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("opening-angle"));
    std::fs::remove_file(&path).ok();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_sensitivities_have_the_profile_rows_and_the_opening_row_follows_the_ellipse() {
    // README: knot (r, c) of a diamond net at angular coordinate u = (c − r/2)/N; row 0 is the
    // opening, fixed at (0, a cos 2πu, b sin 2πu). Its mean radius moves with the semi-axes as
    // the mean of ∂ρ/∂a = a cos²(2πu)/ρ, ∂ρ/∂b = b sin²(2πu)/ρ, and its x never moves.
    let (n, a, b) = (8, 0.05, 0.04);
    let text = format!(
        r#"{{"net": {{{SMALL}}}, "opening": {{"shape": "ellipse", "a": {a}, "b": {b}}}, "flow": [1, 0.05, 0.02]}}"#
    );
    let path = temp_file("sensitivities.json", &text);
    let out = codend(&["solve", path.to_str().unwrap(), "--json", "--sensitivities"]);
    std::fs::remove_file(&path).ok();
    let v = parsed(&out, "--sensitivities");
    let s = &v["sensitivities"];
    let inputs = s["inputs"].as_array().unwrap().len();
    assert_eq!(inputs, 6);
    assert_eq!(s["matrix"].as_array().unwrap().len(), 12);
    let rows = v["profile"]["x"].as_array().unwrap().len();
    for quantity in ["x", "radius", "opening_angle"] {
        let m = s["profile"][quantity].as_array().unwrap();
        assert_eq!(
            m.len(),
            rows,
            "{quantity}: a row of derivatives per knot row"
        );
        assert!(m.iter().all(|r| r.as_array().unwrap().len() == inputs));
    }
    assert_eq!(
        s["catch_front_opening_angle"].as_array().unwrap().len(),
        inputs
    );
    let entry = |quantity: &str, row: usize, input: usize| {
        s["profile"][quantity][row][input].as_f64().unwrap()
    };
    let (mut da, mut db) = (0.0, 0.0);
    for c in 0..n {
        let angle = 2.0 * std::f64::consts::PI * c as f64 / n as f64;
        let rho = (a * angle.cos()).hypot(b * angle.sin());
        da += a * angle.cos().powi(2) / rho / n as f64;
        db += b * angle.sin().powi(2) / rho / n as f64;
    }
    // Exact sums of a few terms: rounding only.
    assert!(
        (entry("radius", 0, 3) - da).abs() <= 1e-12,
        "{}",
        entry("radius", 0, 3)
    );
    assert!(
        (entry("radius", 0, 4) - db).abs() <= 1e-12,
        "{}",
        entry("radius", 0, 4)
    );
    for input in 0..inputs {
        assert_eq!(entry("x", 0, input), 0.0, "the opening stays at x = 0");
    }
    // The rows behind move along the flow: a faster flow stretches the net (x grows).
    assert!(entry("x", rows - 1, 0) > 0.0);
}
