//! The `codend` command line: solve a scene, compare with the paper, build the FMU.
//!
//! ```text
//! codend solve SCENE [--json [--sensitivities]] [--method newton|cg] [--tol N] [--max-iterations K] [--out DIR] [--colour stretch|opening-angle]
//! codend paper [--out DIR] [--paper-cg CAP]
//! codend fmu [--out PATH] [--library PATH]
//! codend demo [--out DIR]
//! ```
//! SCENE is a scene file (JSON, see `codend::scene::SceneConfig`) or a built-in name:
//! `paper-circle`, `paper-ellipse`, `paper-square`, `paper-four-knots`.

mod report;

use codend::scene::{Method, Scene, SceneConfig, Sensitivities, SolverSettings};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const USAGE: &str = "usage:
  codend solve SCENE [--json [--sensitivities]] [--method newton|cg] [--tol N] [--max-iterations K] [--out DIR] [--colour stretch|opening-angle]
      solve a scene (a JSON scene file or one of: paper-circle, paper-ellipse, paper-square,
      paper-four-knots); without --json print a table and write DIR/NAME.mesh (medit),
      DIR/NAME.vtu (ParaView), DIR/NAME-side.png and DIR/NAME-front.png (default DIR: out),
      their twines coloured by stretch (default) or by the meshes' opening angle;
      --sensitivities adds the matrix d outputs / d inputs at the equilibrium to the JSON
  codend paper [--out DIR] [--paper-cg CAP]
      solve the four paper scenes and print ours beside the paper's max stretch; with
      --paper-cg also run the paper's method (PR-CG from its cone, its stopping rule: relative
      energy change averaged over 10 iterations < 1e-9), capped at CAP iterations
  codend fmu [--out PATH] [--library PATH]
      package CodEnd.fmu (default PATH: CodEnd.fmu) from the cdylib next to this program
  codend demo [--out DIR]
      the main job: solve paper-circle, print it, write its pictures and CodEnd.fmu";

/// Parsed options of a command.
struct Options {
    positional: Vec<String>,
    json: bool,
    /// `solve --json --sensitivities`: add `d outputs / d inputs`.
    sensitivities: bool,
    method: Option<Method>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    out: Option<PathBuf>,
    library: Option<PathBuf>,
    /// `paper --paper-cg [CAP]`: also run the paper's method, capped at CAP iterations.
    paper_cg: Option<usize>,
    /// `solve --colour`: what the pictures colour the twines by.
    colour: Option<report::Colour>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        positional: Vec::new(),
        json: false,
        sensitivities: false,
        method: None,
        tolerance: None,
        max_iterations: None,
        out: None,
        library: None,
        paper_cg: None,
        colour: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--json" => o.json = true,
            "--sensitivities" => o.sensitivities = true,
            "--method" => {
                o.method = Some(match value("--method")?.as_str() {
                    "newton" => Method::Newton,
                    "cg" => Method::Cg,
                    m => return Err(format!("unknown method '{m}' (newton or cg)")),
                })
            }
            "--tol" => {
                let v = value("--tol")?;
                let t: f64 = v
                    .parse()
                    .map_err(|_| format!("--tol: '{v}' is not a number"))?;
                if !(t.is_finite() && t > 0.0) {
                    return Err(format!("--tol must be finite and > 0, got {v}"));
                }
                o.tolerance = Some(t);
            }
            "--max-iterations" => {
                let v = value("--max-iterations")?;
                o.max_iterations = Some(
                    v.parse()
                        .map_err(|_| format!("--max-iterations: '{v}' is not a count"))?,
                );
            }
            "--out" => o.out = Some(PathBuf::from(value("--out")?)),
            "--colour" => {
                o.colour = Some(match value("--colour")?.as_str() {
                    "stretch" => report::Colour::Stretch,
                    "opening-angle" => report::Colour::OpeningAngle,
                    c => {
                        return Err(format!(
                            "unknown colouring '{c}' (stretch or opening-angle)"
                        ))
                    }
                })
            }
            "--library" => o.library = Some(PathBuf::from(value("--library")?)),
            "--paper-cg" => {
                let v = value("--paper-cg")?;
                o.paper_cg = Some(
                    v.parse()
                        .map_err(|_| format!("--paper-cg: '{v}' is not an iteration count"))?,
                );
            }
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => o.positional.push(s.to_string()),
        }
    }
    Ok(o)
}

/// Loads a scene by built-in name or file path; returns it with its name and base folder.
fn load_scene(arg: &str) -> Result<(SceneConfig, String, Option<PathBuf>), String> {
    if let Some(config) = SceneConfig::builtin(arg) {
        return Ok((config, arg.to_string(), None));
    }
    let path = Path::new(arg);
    let text = std::fs::read_to_string(path).map_err(|e| {
        format!(
            "'{arg}' is neither a built-in scene ({}) nor a readable file: {e}",
            SceneConfig::BUILTIN.join(", ")
        )
    })?;
    let config = SceneConfig::from_json(&text)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    Ok((config, name, path.parent().map(Path::to_path_buf)))
}

fn apply_solver_options(config: &mut SceneConfig, o: &Options) {
    let s: &mut SolverSettings = &mut config.solver;
    if let Some(m) = o.method {
        if m != s.method && o.max_iterations.is_none() {
            s.max_iterations = SolverSettings::default_max_iterations(m);
        }
        s.method = m;
    }
    if let Some(t) = o.tolerance {
        s.tolerance = t;
    }
    if let Some(k) = o.max_iterations {
        s.max_iterations = k;
    }
}

fn solve(o: &Options) -> Result<(), String> {
    let [scene_arg] = o.positional.as_slice() else {
        return Err("solve needs exactly one SCENE".into());
    };
    let (mut config, name, base) = load_scene(scene_arg)?;
    apply_solver_options(&mut config, o);
    if o.sensitivities && !o.json {
        return Err("--sensitivities goes with --json".into());
    }
    if o.colour.is_some() && o.json {
        return Err("--colour is for the pictures, which --json does not write".into());
    }
    let mut scene = Scene::new(&config, base.as_deref()).map_err(|e| e.to_string())?;
    if o.json {
        let sensitivities = if o.sensitivities {
            let t = std::time::Instant::now();
            let s = scene.sensitivities().map_err(|e| e.to_string())?;
            let shapes = (0..Sensitivities::INPUTS.len())
                .map(|j| scene.shape_change(&Sensitivities::unit(j)))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| e.to_string())?;
            Some((s, shapes, t.elapsed().as_secs_f64()))
        } else {
            None
        };
        println!(
            "{}",
            report::json(&scene, &name, &config, sensitivities.as_ref())
        );
        return Ok(());
    }
    print!("{}", report::table(&scene, &name, &config));
    let dir = o.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    let colour = o.colour.unwrap_or(report::Colour::Stretch);
    for path in report::write_pictures(&scene, &name, &dir, colour)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn paper(o: &Options) -> Result<(), String> {
    let dir = o.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    report::paper_comparison(&dir, o.paper_cg)
}

fn fmu(o: &Options) -> Result<PathBuf, String> {
    let out = o.out.clone().unwrap_or_else(|| PathBuf::from("CodEnd.fmu"));
    let library = o
        .library
        .clone()
        .unwrap_or_else(codend_cli::archive::default_library_path);
    if !library.exists() {
        return Err(format!(
            "the FMU library {} does not exist: build it with `cargo build --release`",
            library.display()
        ));
    }
    codend_cli::archive::write_fmu(&out, &library)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    println!("wrote {} (library {})", out.display(), library.display());
    println!(
        "wrote {} (the OSP-IS port description, where libcosim looks for it)",
        codend_cli::archive::osp_description_path(&out).display()
    );
    Ok(out)
}

fn demo(o: &Options) -> Result<(), String> {
    let solve_options = Options {
        positional: vec!["paper-circle".into()],
        json: false,
        sensitivities: false,
        method: None,
        tolerance: None,
        max_iterations: None,
        out: o.out.clone(),
        library: None,
        paper_cg: None,
        colour: None,
    };
    solve(&solve_options)?;
    let fmu_options = Options {
        positional: Vec::new(),
        out: None,
        library: o.library.clone(),
        ..solve_options
    };
    fmu(&fmu_options).map(|_| ())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((command, rest)) = args.split_first() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let options = match parse(rest) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("codend: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let result = match command.as_str() {
        "solve" => solve(&options),
        "paper" => paper(&options),
        "fmu" => fmu(&options).map(|_| ()),
        "demo" => demo(&options),
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(format!("unknown command '{other}'\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("codend: {e}");
            ExitCode::FAILURE
        }
    }
}
