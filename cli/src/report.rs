//! What the command line prints and writes: the JSON object, the readable table, the pictures
//! and meshes, and the comparison with the paper's figures.

use codend::model::{
    knot_opening_angles, LoadModel, NetForces, RowShape, SlackStiffness, TotalEnergy,
};
use codend::net::CONE_STRETCH;
use codend::scene::{EnergyObjective, Method, Scene, SceneConfig, Sensitivities, ShapeChange};
use codend::solver::{ConjugateGradient, ConjugateGradientParams, PaperStoppingRule};
use codend_cli::export::{
    twine_stretches, write_front_view, write_front_view_coloured, write_medit, write_side_view,
    write_side_view_coloured, write_vtu, Colouring,
};
use nalgebra::Vector3;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The paper's max stretch of its scenes (Section 5); the square's is not given.
const PAPER_MAX_STRETCH: [(&str, Option<f64>, u32); 4] = [
    ("paper-circle", Some(1.000_684_9), 10_667),
    ("paper-ellipse", Some(1.001_494_5), 13_206),
    ("paper-square", None, 0),
    ("paper-four-knots", Some(1.0154), 12_998),
];

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Newton => "newton",
        Method::Cg => "cg",
    }
}

/// The `--json` object (field names are a contract; add, never rename). With `sensitivities`
/// (the matrix, the shape outputs' change per unit change of each input, and the seconds it
/// took), a `sensitivities` object: `outputs` and `inputs` (the FMU's variable names),
/// `matrix` (`matrix[i][j]` = d outputs[i] / d inputs[j]), `profile` (`x`, `radius`,
/// `opening_angle`, each `[row][j]` = d profile.*[row] / d inputs[j]),
/// `catch_front_opening_angle` (`[j]`) and `seconds`.
pub fn json(
    scene: &Scene,
    name: &str,
    config: &SceneConfig,
    sensitivities: Option<&(Sensitivities, Vec<ShapeChange>, f64)>,
) -> String {
    let o = scene.outputs();
    let r = scene.last_report();
    let v = |x: nalgebra::Vector3<f64>| [x.x, x.y, x.z];
    let mut object = json!({
        "scene": name,
        "codend": v(o.codend),
        "opening_force": v(o.opening_force),
        "applied_load": v(o.applied_load),
        "max_stretch": o.max_stretch,
        "max_tension": o.max_tension,
        "energy": o.energy,
        "iterations": r.iterations,
        "residual": o.residual,
        "converged": r.converged,
        "termination": r.termination.to_string(),
        "solve_seconds": r.seconds,
        "nodes": scene.net().nodes.len(),
        "twines": scene.net().twines.len(),
        "free_nodes": scene.net().free_count(),
        "slack_twines": o.slack_twines,
        "length": o.length,
        "max_radius": o.max_radius,
        "method": method_name(config.solver.method),
        "tolerance": config.solver.tolerance,
        "factorisations": r.factorisations,
        "gradients": r.gradients,
        "substeps": r.substeps,
        "mirrored": r.mirrored,
        "mirror_planes": r.mirror_planes,
        "reflected": r.reflected,
        "load_updates": r.load_updates,
        "catch_front_radius": o.catch_front_radius,
        "catch_front_opening_angle": scene.catch_front_opening_angle(),
        "mesh": config.mesh.name(),
        "opening_stiffness": config.opening_stiffness,
        "profile": profile_json(scene),
    });
    if let Some((s, shapes, seconds)) = sensitivities {
        let rows = shapes.first().map_or(0, |c| c.profile.len());
        let per_row = |quantity: fn(&RowShape) -> f64| {
            (0..rows)
                .map(|r| shapes.iter().map(|c| quantity(&c.profile[r])).collect())
                .collect::<Vec<Vec<f64>>>()
        };
        object["sensitivities"] = json!({
            "outputs": Sensitivities::OUTPUTS,
            "inputs": Sensitivities::INPUTS,
            "matrix": s.matrix,
            "profile": {
                "x": per_row(|r| r.x),
                "radius": per_row(|r| r.radius),
                "opening_angle": per_row(|r| r.opening_angle),
            },
            "catch_front_opening_angle": shapes
                .iter()
                .map(|c| c.catch_front_opening_angle)
                .collect::<Vec<_>>(),
            "seconds": seconds,
        });
    }
    object.to_string()
}

/// `profile`: per knot row from the opening to the last before the cod-end node, its mean x
/// (m), mean distance from the axis (m) and mean mesh opening angle (rad), as three arrays;
/// empty for a net file.
fn profile_json(scene: &Scene) -> serde_json::Value {
    let rows = scene.profile();
    json!({
        "x": rows.iter().map(|r| r.x).collect::<Vec<_>>(),
        "radius": rows.iter().map(|r| r.radius).collect::<Vec<_>>(),
        "opening_angle": rows.iter().map(|r| r.opening_angle).collect::<Vec<_>>(),
    })
}

/// What the pictures colour the twines by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colour {
    /// Stretch L/l0.
    Stretch,
    /// The mean opening angle of the meshes at the twine's ends, degrees (generated nets).
    OpeningAngle,
}

/// Per twine, the mean of its ends' knot opening angles (degrees; the cod-end node has none,
/// so its twines take the other end's). Fails for a net file, which has no meshes.
fn twine_opening_angles(scene: &Scene) -> Result<Vec<f64>, String> {
    let codend = scene
        .codend()
        .ok_or("--colour opening-angle needs a generated cod-end (a net file has no meshes)")?;
    let knots = knot_opening_angles(codend, scene.positions());
    Ok(scene
        .net()
        .twines
        .iter()
        .map(|t| {
            let ends: Vec<f64> = [knots[t.a], knots[t.b]]
                .into_iter()
                .filter(|a| a.is_finite())
                .collect();
            ends.iter().sum::<f64>() / ends.len() as f64 * (180.0 / std::f64::consts::PI)
        })
        .collect())
}

/// The readable table.
pub fn table(scene: &Scene, name: &str, config: &SceneConfig) -> String {
    let o = scene.outputs();
    let r = scene.last_report();
    let net = scene.net();
    let mut s = String::new();
    let mut line = |k: &str, v: String| s.push_str(&format!("  {k:<22} {v}\n"));
    line("scene", name.to_string());
    line(
        "net",
        format!(
            "{} nodes, {} twines, {} free nodes",
            net.nodes.len(),
            net.twines.len(),
            net.free_count()
        ),
    );
    line(
        "solver",
        format!(
            "{} to {:.1e} N: {} after {} iterations ({} factorisations, {} gradients, {} \
             load updates) in {:.3} s",
            method_name(config.solver.method),
            config.solver.tolerance,
            r.termination,
            r.iterations,
            r.factorisations,
            r.gradients,
            r.load_updates,
            r.seconds
        ),
    );
    line("residual", format!("{:.3e} N", o.residual));
    line(
        "cod-end position",
        format!(
            "({:.9}, {:.3e}, {:.3e}) m",
            o.codend.x, o.codend.y, o.codend.z
        ),
    );
    line(
        "force on opening",
        format!(
            "({:.6}, {:.3e}, {:.3e}) N",
            o.opening_force.x, o.opening_force.y, o.opening_force.z
        ),
    );
    line(
        "applied load",
        format!(
            "({:.6}, {:.3e}, {:.3e}) N",
            o.applied_load.x, o.applied_load.y, o.applied_load.z
        ),
    );
    line("max stretch", format!("{:.10}", o.max_stretch));
    line("max tension", format!("{:.6} N", o.max_tension));
    line("slack twines", o.slack_twines.to_string());
    line("energy", format!("{:.9} J", o.energy));
    line("net length", format!("{:.6} m", o.length));
    line("max radius", format!("{:.6} m", o.max_radius));
    s
}

/// Writes NAME.mesh, NAME.vtu, NAME-side.png and NAME-front.png into `dir`, the pictures'
/// twines coloured by `colour`.
pub fn write_pictures(
    scene: &Scene,
    name: &str,
    dir: &Path,
    colour: Colour,
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let net = scene.net();
    let x = scene.positions();
    let o = scene.outputs();
    let title = format!(
        "{name}: cod-end at x = {:.3} m, max stretch {:.6}, drag {:.2} N",
        o.codend.x, o.max_stretch, o.opening_force.x
    );
    let paths = [
        dir.join(format!("{name}.mesh")),
        dir.join(format!("{name}.vtu")),
        dir.join(format!("{name}-side.png")),
        dir.join(format!("{name}-front.png")),
    ];
    let err = |p: &Path, e: std::io::Error| format!("cannot write {}: {e}", p.display());
    write_medit(&paths[0], net, x).map_err(|e| err(&paths[0], e))?;
    write_vtu(&paths[1], net, x, &twine_stretches(net, x)).map_err(|e| err(&paths[1], e))?;
    match colour {
        Colour::Stretch => {
            write_side_view(&paths[2], net, x, &title).map_err(|e| err(&paths[2], e))?;
            write_front_view(&paths[3], net, x, &title).map_err(|e| err(&paths[3], e))?;
        }
        Colour::OpeningAngle => {
            let values = twine_opening_angles(scene)?;
            let colouring = Colouring {
                label: "opening angle deg",
                values: &values,
                // A thousandth of a degree: rounding, not a shape.
                uniform_below: 1e-3,
            };
            write_side_view_coloured(&paths[2], net, x, &title, &colouring)
                .map_err(|e| err(&paths[2], e))?;
            write_front_view_coloured(&paths[3], net, x, &title, &colouring)
                .map_err(|e| err(&paths[3], e))?;
        }
    }
    Ok(paths.to_vec())
}

/// Runs the paper's method on a scene: PR-CG from the paper's cone, stopped by the paper's rule
/// (relative energy change averaged over the last 10 iterations below 1e-9) or at `cap`
/// iterations. Returns (iterations, residual N, max stretch, cod-end x m, why it stopped).
fn paper_cg(scene: &Scene, cap: usize) -> (usize, f64, f64, f64, String) {
    let codend = scene.codend().expect("built-in scenes are cod-ends");
    let net = scene.net();
    let cone = codend.cone(CONE_STRETCH);
    let mut energy = TotalEnergy::new(net, scene.law().clone(), SlackStiffness::default());
    energy.set_reference(&cone);
    let radial: Vec<_> = (0..net.nodes.len())
        .map(|i| codend.radial_direction(i))
        .collect();
    let mut loads = vec![Vector3::zeros(); net.nodes.len()];
    LoadModel::paper().nodal_loads(net, &radial, scene.inputs().flow, &mut loads);
    energy.set_loads(&loads);
    let mut objective = EnergyObjective(&energy);
    let mut z = vec![0.0; energy.dim()];
    let params = ConjugateGradientParams {
        tolerance: 1e-12,
        max_iterations: cap,
        paper_rule: Some(PaperStoppingRule::default()),
        ..Default::default()
    };
    let report = ConjugateGradient::new(z.len()).minimise(&mut objective, &mut z, &params, |_| {});
    let mut positions = Vec::new();
    energy.positions(&z, &mut positions);
    let forces = NetForces::compute(net, scene.law(), &positions);
    (
        report.iterations,
        report.residual,
        forces.max_stretch,
        positions[codend.codend_node].x,
        report.termination.to_string(),
    )
}

/// Solves the four paper scenes and prints ours beside the paper's figures; with `paper_cg`
/// also runs the paper's own method (PR-CG from the cone with its stopping rule).
pub fn paper_comparison(dir: &Path, paper_cg_cap: Option<usize>) -> Result<(), String> {
    println!(
        "{:<18} {:>6} {:>10} {:>8} {:>12} {:>13} {:>13} {:>10}",
        "scene",
        "iters",
        "residual",
        "time s",
        "cod-end x m",
        "max stretch",
        "paper",
        "paper CG it"
    );
    for (name, paper, paper_iterations) in PAPER_MAX_STRETCH {
        let config = SceneConfig::builtin(name).expect("built-in scene");
        let scene = Scene::new(&config, None).map_err(|e| format!("{name}: {e}"))?;
        let o = scene.outputs();
        let r = scene.last_report();
        println!(
            "{:<18} {:>6} {:>10.2e} {:>8.3} {:>12.6} {:>13.7} {:>13} {:>10}",
            name,
            r.iterations,
            o.residual,
            r.seconds,
            o.codend.x,
            o.max_stretch,
            paper.map_or("-".into(), |p| format!("{p:.7}")),
            if paper_iterations > 0 {
                paper_iterations.to_string()
            } else {
                "-".into()
            }
        );
        write_pictures(&scene, name, dir, Colour::Stretch)?;
        if let Some(cap) = paper_cg_cap {
            let (iterations, residual, stretch, x, why) = paper_cg(&scene, cap);
            println!(
                "{:<18} {:>6} {:>10.2e} {:>8} {:>12.6} {:>13.7}   <- paper's method: PR-CG from \
                 the cone, {why}; cod-end off ours by {:.2e} m",
                "  paper's CG",
                iterations,
                residual,
                "",
                x,
                stretch,
                (x - o.codend.x).abs()
            );
        }
    }
    println!(
        "\nWhy ours differ from the paper's figures: our equilibria are converged to a residual \
         force below 1e-6 N at every knot and agree with an independent solver's to 1e-9 \
         (shared/reference/paper-scenes.json). The paper stopped its Polak-Ribiere CG by a \
         relative energy change below 1e-9 (averaged over past iterations), which on these \
         stiff nets leaves residual forces of newtons: the energy is flat while the shape is \
         still moving (the paper notes visible changes in its last 4,000 iterations). An \
         independent PR-CG passes the paper's circle value 1.0006849 at about 15,000 \
         iterations with a 7 N residual. The paper also leaves details of its net \
         construction unstated (the closing of the cod-end, the exact cone), so its figures \
         are an unconverged point on a slightly different net; `codend solve SCENE --method \
         cg` shows our own PR-CG's progress. Pictures and meshes are in {}.",
        dir.display()
    );
    Ok(())
}
