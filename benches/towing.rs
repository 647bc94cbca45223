//! The user's case: a trawl co-simulation where every input changes at every step. Each
//! scenario drives one scene through a smooth path of inputs (speed, yaw, opening, catch) at a
//! fixed communication step, exactly as a master stepping the FMU would (`Scene::update` is what
//! `fmi2DoStep` calls), and reports per-step time (median, p95, max), solver work and failures.
//!
//! `cargo bench --bench towing` (CODEND_BENCH_QUICK=1: the 50×26 net only, shorter runs);
//! `CODEND_TOWING_BUDGET=S` caps each scenario's wall time (default 120 s; the steps done are
//! reported); `CODEND_TOWING_FILTER=TEXT` runs the scenarios whose name contains it (and the
//! single changes whose scenario or label does); `CODEND_TOWING_SINGLES=off` skips the single
//! changes (for instruction counts of the paths alone); `CODEND_TOWING_STEPS=N` stops each
//! path after N steps (instruction counts of the same steps where the time budget would cut
//! them: the paper net under callgrind). Writes target/bench/towing.md for BENCHMARKS.md.

mod common;

use codend::scene::StepMethod;
use common::towing::{scenarios, single_changes, Net, Run, Scenario};
use std::fmt::Write;

fn main() {
    let quick = common::quick();
    let budget = common::env_usize("CODEND_TOWING_BUDGET", 120) as f64;
    let max_steps = common::env_usize("CODEND_TOWING_STEPS", usize::MAX);
    let filter = std::env::var("CODEND_TOWING_FILTER").unwrap_or_default();
    let singles = std::env::var("CODEND_TOWING_SINGLES").as_deref() != Ok("off");
    let methods: Vec<StepMethod> = match std::env::var("CODEND_TOWING_METHOD").as_deref() {
        Ok("new") => vec![StepMethod::PredictorCorrector],
        Ok("previous") => vec![StepMethod::Minimise],
        _ => vec![StepMethod::PredictorCorrector, StepMethod::Minimise],
    };
    let nets: &[Net] = if quick {
        &[Net::Small]
    } else {
        &[Net::Small, Net::Paper]
    };
    let mut md = String::new();
    let _ = writeln!(md, "## Towing: every input changing at every step\n");
    let _ =
        writeln!(
        md,
        "Command: `cargo bench --bench towing`{}. Each scenario steps one scene through a smooth \
         path of inputs at a fixed communication step, as a master stepping `CodEnd.fmu` does \
         (`Scene::update`, what `fmi2DoStep` calls), from the cold equilibrium at the path's \
         start (not timed). Per-step wall time on one thread; iterations, factorisations, load \
         updates and sub-steps per step from the solve reports; a failed step (the FMU's \
         `fmi2Discard`) is counted and the run goes on from the kept equilibrium. Tolerance \
         1e-6 N unless said. A scenario stops after {budget:.0} s of stepping \
         (`CODEND_TOWING_BUDGET`); the steps column says how many were done.\n",
        if quick { " (quick mode: 50×26 net only)" } else { "" }
    );
    let _ = writeln!(md, "{}\n", Scenario::legend());
    let _ = writeln!(md, "{}", Run::table_header());
    for &net in nets {
        for scenario in methods.iter().flat_map(|&m| scenarios(net, quick, m)) {
            if !scenario.name().contains(&filter) {
                continue;
            }
            eprintln!("== {}", scenario.name());
            let run = scenario.run(budget, max_steps);
            eprintln!("{}", run.table_row());
            let _ = writeln!(md, "{}", run.table_row());
        }
    }
    let _ = writeln!(
        md,
        "\n### Single large changes inside one step\n\nFrom the equilibrium at (1, 0, 0) m/s \
         and the scene's opening, one `Scene::update` to the changed inputs (sub-steps inside \
         the step allowed); time of that one step.\n"
    );
    let _ = writeln!(md, "{}", Run::single_header());
    for &net in nets {
        for (label, scenario) in methods.iter().flat_map(|&m| single_changes(net, m)) {
            if !singles || !scenario.name().contains(&filter) && !label.contains(&filter) {
                continue;
            }
            let row = scenario.single_step_row(label);
            eprintln!("{row}");
            let _ = writeln!(md, "{row}");
        }
    }
    let path = common::markdown_dir().join("towing.md");
    std::fs::write(&path, md).expect("write the Markdown section");
    eprintln!("wrote {}", path.display());
}
