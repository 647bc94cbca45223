//! The work-precision section of one built-in scene (paper-circle, paper-ellipse): the
//! reference, the cold and warm cases of every method, the check of the warm-start emulation
//! against `Scene::update`, the headline rows at the default tolerance, the comparison with the
//! independent solver's reference, and where the paper's own stopping rule stops.

use crate::common::duration;
use crate::problem::{Answer, Problem};
use crate::runs::{
    cold_run, guess_of, median_run, solve_reference, solved_workspace, warm_run, Method, Start,
};
use crate::tables::{case_table, sci, stop_reason, work_precision_plot, Case};
use crate::tracker::Run;
use crate::{
    Mode, DEFAULT_LEVEL, FLOW_CHANGE, LEVELS, OPENING_CHANGE, PAPER_CG, REFERENCE_TOLERANCE,
    TOLERANCES,
};
use codend::scene::{Inputs, Scene, SceneConfig, SolverSettings};
use codend::solver::{PaperStoppingRule, Termination};
use std::fmt::Write as _;

/// Work-precision of one scene: cold and warm cases, and the paper's stopping rule.
pub fn scene_section(md: &mut String, headline: &mut Vec<String>, name: &str, mode: &Mode) {
    let config = SceneConfig::builtin(name).expect("built-in scene");
    let problem = Problem::new(&config);
    let guess = guess_of(&config);
    let reference = solve_reference(&problem, &guess);
    eprintln!("{name}: reference at {:.1e} N", reference.answer.residual);

    // Warm targets.
    let mut flow_config = config.clone();
    flow_config.flow = [FLOW_CHANGE * config.flow[0], config.flow[1], config.flow[2]];
    let (a, b) = config.opening.size();
    let mut opening_config = config.clone();
    opening_config.opening = config
        .opening
        .with_size(OPENING_CHANGE * a, OPENING_CHANGE * b);
    let targets = [
        (
            "warm: flow +5 %",
            "warm start after a 5 % flow change",
            Problem::new(&flow_config),
            &flow_config,
        ),
        (
            "warm: opening +2 %",
            "warm start after a 2 % opening change",
            Problem::new(&opening_config),
            &opening_config,
        ),
    ];

    let mut cases = Vec::new();
    // Cold.
    let mut methods = vec![
        ("Newton (codend default)", Method::Newton, Start::Guess),
        (
            "Newton, refactorise every step",
            Method::NewtonNoLag,
            Start::Guess,
        ),
        ("PR-CG from the sector guess", Method::Cg, Start::Guess),
        (
            "the paper's method: PR-CG from the cone, its stopping rule",
            Method::PaperCg,
            Start::Cone,
        ),
    ];
    if mode.newton_from_cone {
        methods.push(("Newton from the cone", Method::Newton, Start::Cone));
    }
    let mut runs = Vec::new();
    let mut paper_run = None;
    for (label, method, start) in methods {
        let repeats = if !method.is_newton() { 1 } else { mode.repeats };
        let r = median_run(
            (0..repeats)
                .map(|_| {
                    let cap = if method == Method::PaperCg {
                        mode.paper_cap
                    } else {
                        mode.cg_cap
                    };
                    cold_run(&config, &problem, method, start, cap)
                })
                .collect(),
        );
        eprintln!(
            "{name} cold {label}: {} iterations, {:.3} s",
            r.end.iteration, r.end.seconds
        );
        if method == Method::PaperCg {
            paper_run = Some(r.clone());
        }
        runs.push((label.to_string(), r));
    }
    cases.push(Case {
        title: format!("{name}, cold start (time includes building the net and the start)"),
        short: "cold start",
        runs,
        reference: reference.answer,
    });

    // Warm: every run starts from the same base equilibrium and, for Newton, from the workspace
    // a scene holds after solving it (rebuilt for each run).
    let mut base_energy = problem.energy();
    let (_, base, base_report) =
        solved_workspace(&problem, &guess, &mut base_energy, TOLERANCES[LEVELS - 1]);
    let mut scene_check = Vec::new();
    for (short, title, target, target_config) in &targets {
        let target_reference = solve_reference(target, &guess_of(target_config));
        let mut runs = Vec::new();
        for (label, method) in [
            ("Newton (codend default)", Method::Newton),
            ("Newton, refactorise every step", Method::NewtonNoLag),
            ("PR-CG", Method::Cg),
        ] {
            let repeats = if !method.is_newton() { 1 } else { mode.repeats };
            let mut repeated = Vec::new();
            for _ in 0..repeats {
                let mut energy = problem.energy();
                let mut newton = method.is_newton().then(|| {
                    solved_workspace(&problem, &guess, &mut energy, TOLERANCES[LEVELS - 1]).0
                });
                repeated.push(warm_run(
                    &base,
                    problem.size,
                    target,
                    &mut energy,
                    method,
                    newton.as_mut(),
                    mode.cg_cap,
                ));
            }
            let r = median_run(repeated);
            eprintln!(
                "{name} {short} {label}: {} iterations, {:.3} s",
                r.end.iteration, r.end.seconds
            );
            runs.push((label.to_string(), r));
        }
        // The same step through the library: Scene::update from a scene solved to 1e-10 N.
        let mut scene_config = config.clone();
        scene_config.solver.tolerance = TOLERANCES[LEVELS - 1];
        let ours = runs[0].1.reached[DEFAULT_LEVEL];
        let library = Scene::new(&scene_config, None).and_then(|mut scene| {
            scene.set_settings(SolverSettings {
                tolerance: TOLERANCES[DEFAULT_LEVEL],
                ..scene.settings()
            });
            scene.update(Inputs {
                flow: target.flow,
                opening_a: target.size.0,
                opening_b: target.size.1,
                ..scene.inputs()
            })
        });
        scene_check.push(match library {
            Ok(report) => format!(
                "{short}: `Scene::update` to 1e-6 N took {} iterations ({} factorisations) in \
                 {}; the emulation above reached 1e-6 N at iteration {} in {}.",
                report.iterations,
                report.factorisations,
                duration(report.seconds),
                ours.map_or("-".into(), |p| p.iteration.to_string()),
                ours.map_or("-".into(), |p| duration(p.seconds)),
            ),
            Err(e) => format!("{short}: the library path could not be checked: {e}"),
        });
        cases.push(Case {
            title: format!("{name}, {title}"),
            short,
            runs,
            reference: target_reference.answer,
        });
    }

    // Markdown.
    let plot_name = work_precision_plot(name, &cases, mode.quick);
    writeln!(
        md,
        "### {name} ({} nodes, {} unknowns)\n\n![work-precision {name}](docs/bench/{plot_name})\n\n\
         Reference: Newton from the sector guess to {:.0e} N: {} after {} iterations at a residual \
         of {:.1e} N; cod-end x = {:.9} m, opening force x = {:.6} N, max stretch = {:.9}. The \
         warm cases start from the equilibrium of a cold solve to 1e-10 N ({} Newton steps, \
         residual {:.1e} N; its workspace, with the factorisation of its last refactorising step, \
         is what the warm Newton runs start with — a scene initialised at 1e-6 N may have none, \
         see the FMU section) and are compared with the reference at their own inputs. PR-CG \
         runs are capped at {} iterations (the paper's method at {}) and run once; Newton times \
         are medians of {} runs.\n",
        problem.net.nodes.len(),
        3 * problem.net.fixed.iter().filter(|f| !**f).count(),
        REFERENCE_TOLERANCE,
        reference.termination,
        reference.iterations,
        reference.answer.residual,
        reference.answer.codend.x,
        reference.answer.force.x,
        reference.answer.max_stretch,
        base_report.iterations,
        base_report.residual,
        mode.cg_cap,
        mode.paper_cap,
        mode.repeats,
    )
    .unwrap();
    if reference.answer.residual > REFERENCE_TOLERANCE {
        writeln!(
            md,
            "**The reference did not reach {REFERENCE_TOLERANCE:.0e} N** (rounding): the smallest \
             residual reached, {:.1e} N, is used; errors below ~1e-10 are at its own accuracy.\n",
            reference.answer.residual
        )
        .unwrap();
    }
    if let Some(line) = independent_reference(name, &reference.answer) {
        writeln!(md, "{line}\n").unwrap();
    }
    for case in &cases {
        case_table(md, case);
    }
    writeln!(
        md,
        "Check of the warm-start emulation against the library path:\n\n- {}\n",
        scene_check.join("\n- ")
    )
    .unwrap();

    for case in &cases {
        let newton = case.runs[0].1.reached[DEFAULT_LEVEL];
        for (label, run) in &case.runs {
            let p = run.reached[DEFAULT_LEVEL];
            let (time, iterations, error, ratio) = match p {
                Some(p) => (
                    format!("{:.4}", p.seconds),
                    p.iteration.to_string(),
                    sci(p.answer.errors(&case.reference).codend),
                    newton.map_or("-".into(), |n| format!("{:.1}×", p.seconds / n.seconds)),
                ),
                None => (
                    format!(
                        "not reached ({:.1} s, {})",
                        run.end.seconds,
                        stop_reason(run)
                    ),
                    run.end.iteration.to_string(),
                    sci(run.end.answer.errors(&case.reference).codend),
                    "-".into(),
                ),
            };
            headline.push(format!(
                "| {name} | {} | {label} | {time} | {iterations} | {error} | {ratio} |",
                case.short
            ));
        }
    }

    let paper_run = paper_run.expect("the paper's method ran");
    paper_rule(md, name, &paper_run, &reference.answer, mode.paper_cap);
}

/// Compares the reference with the independent solver's (`../shared/reference`), if present.
fn independent_reference(name: &str, ours: &Answer) -> Option<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference/paper-scenes.json");
    let text = std::fs::read_to_string(path).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    let scene = json.get(name)?;
    let x = scene.get("codend")?.get(0)?.as_f64()?;
    let stretch = scene.get("max_stretch")?.as_f64()?;
    Some(format!(
        "Independent solver (Python/scipy Newton, `../shared/reference/paper-scenes.json`): \
         cod-end x differs by {:.1e} m, max stretch by {:.1e}.",
        (ours.codend.x - x).abs(),
        (ours.max_stretch - stretch).abs()
    ))
}

/// Where the paper's method (PR-CG from the cone, stopped when the relative energy change
/// averaged over the last 10 iterations falls below 1e-9) stops.
fn paper_rule(md: &mut String, name: &str, run: &Run, reference: &Answer, cap: usize) {
    let rule = PaperStoppingRule::default();
    let e = run.end.answer.errors(reference);
    let paper = PAPER_CG
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or("- | -".into(), |(_, s, i)| format!("{s:.7} | {i}"));
    writeln!(
        md,
        "#### {name}: the paper's stopping rule\n\n\
         The paper's method as above (PR-CG from the cone), stopped when the relative energy \
         change averaged over the last {} iterations is below {:.0e}, capped at {cap} \
         iterations; the paper reports its own iteration count and max stretch.\n\n\
         | stopped by | iterations | time s | residual N | cod-end error m | opening-force error N | max stretch | max-stretch error | paper's max stretch | paper's iterations |\n\
         |---|---|---|---|---|---|---|---|---|---|\n\
         | {} | {} | {:.2} | {} | {} | {} | {:.7} | {} | {paper} |\n",
        rule.window,
        rule.threshold,
        stop_reason_of(run.termination),
        run.end.iteration,
        run.end.seconds,
        sci(run.end.answer.residual),
        sci(e.codend),
        sci(e.force),
        run.end.answer.max_stretch,
        sci(e.max_stretch),
    )
    .unwrap();
}

fn stop_reason_of(t: Termination) -> String {
    match t {
        Termination::EnergyStagnation => "the paper's rule".into(),
        Termination::MaxIterations => "the cap (rule not met)".into(),
        t => t.to_string(),
    }
}
