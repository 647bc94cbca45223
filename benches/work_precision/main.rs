//! Run time against error (issue 4): what does an answer of a given accuracy cost?
//!
//! For each scene (paper-circle, paper-ellipse) the reference is Newton's equilibrium at a
//! residual of 1e-11 N (or the smallest it reaches). Every method is run once to 1e-10 N
//! with a per-iteration callback; when its residual first reaches each tolerance 1e-1 … 1e-10 N
//! the iterate is taken and compared with the reference: cod-end position (m), force on the
//! opening (N), max stretch, and the residual itself. The iterates of a method do not depend
//! on its tolerance (only where it stops does), so this one run is exactly the set of runs to
//! each tolerance, minus their repeated beginnings. The time of the bookkeeping (copying the
//! accepted iterate, computing its outputs) is measured and subtracted.
//!
//! Starts: cold (building the net and the initial guess included in the time) and warm (from
//! the base equilibrium after a 5 % flow change or a 2 % opening change, guessed the way
//! `Scene::update` does it, with the Newton workspace — and so its lagged factorisation — as
//! a scene holds it after its first solve). Also: the resolution study (the same physical net
//! at 25×13 … 200×104 meshes), the scaling of the cold solve with node count, the paper's own
//! stopping rule, and the FMU-level timings (`fmi2ExitInitializationMode`, `fmi2DoStep`) with
//! peak memory.
//!
//! `cargo bench --bench work_precision`; `CODEND_BENCH_QUICK=1` for the development run (circle
//! only, small caps). Knobs: `CODEND_BENCH_REPEATS`, `CODEND_BENCH_CG_ITERATIONS`,
//! `CODEND_BENCH_PAPER_CG_ITERATIONS`, `CODEND_BENCH_SCENES` (comma-separated names). Writes
//! `target/bench/work-precision.md` and the PNGs in `docs/bench/`.
//!
//! Here: the constants, the run's mode and `main`, which writes the report in this order: the
//! FMU timings (`fmu_timings.rs`), where the time goes (`profile.rs`), one work-precision
//! section per scene (`scenes.rs`), the resolution study (`resolution.rs`) and the scaling
//! (`scaling.rs`). Under them: the cod-end solved and the answer read off an iterate
//! (`problem.rs`), the instrumented run (`tracker.rs`), the cold, warm and reference runs
//! (`runs.rs`), and the tables and plots (`tables.rs`).

#[path = "../common/mod.rs"]
mod common;
// The in-process FMI master of the C-ABI tests, which the FMU timings drive (without a logger);
// the master needs the tests' capturing logger module beside it, at the crate root.
#[path = "../../tests/fmi_log/mod.rs"]
mod fmi_log;
#[path = "../../tests/fmi_master/mod.rs"]
mod fmi_master;

mod fmu_timings;
mod problem;
mod profile;
mod resolution;
mod runs;
mod scaling;
mod scenes;
mod tables;
mod tracker;

use common::{env_usize, proc_status_kb};
use fmu_timings::{fmu_section, memory_child};
use profile::profile_section;
use resolution::resolution_section;
use scaling::scaling_section;
use scenes::scene_section;
use std::fmt::Write as _;
use std::time::Instant;

/// Tolerances on the largest nodal residual force, N.
const TOLERANCES: [f64; 10] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
const LEVELS: usize = TOLERANCES.len();
/// Index of 1e-6 N, the default tolerance, in [`TOLERANCES`].
const DEFAULT_LEVEL: usize = 5;
/// Residual of the reference equilibrium, N.
const REFERENCE_TOLERANCE: f64 = 1e-11;
/// Warm starts: flow speed × 1.05, opening semi-axes × 1.02.
const FLOW_CHANGE: f64 = 1.05;
const OPENING_CHANGE: f64 = 1.02;
/// The paper net (meshes around, along; mesh side, m), which the resolution study scales.
const PAPER_MESHES_AROUND: usize = 100;
const PAPER_MESHES_ALONG: usize = 52;
const PAPER_MESH_SIDE: f64 = 0.05;
/// The paper's max stretch and CG iteration count (its Section 5), for the stopping-rule table.
const PAPER_CG: [(&str, f64, usize); 2] = [
    ("paper-circle", 1.0006849, 10_667),
    ("paper-ellipse", 1.0014945, 13_206),
];
/// Errors below this are drawn at it on the log axes (an exact 0 means the iterate is the
/// reference's own).
const ERROR_FLOOR: f64 = 1e-14;

/// How much to run.
struct Mode {
    quick: bool,
    repeats: usize,
    cg_cap: usize,
    paper_cap: usize,
    scenes: Vec<&'static str>,
    newton_from_cone: bool,
    resolutions: Vec<(usize, usize)>,
    scaling: Vec<usize>,
    scaling_repeats: usize,
    fmu_instances: usize,
    warm_steps: usize,
    unchanged_steps: usize,
}

impl Mode {
    fn from_env() -> Mode {
        let quick = common::quick();
        let mut mode = if quick {
            Mode {
                quick,
                repeats: 3,
                cg_cap: 200,
                paper_cap: 400,
                scenes: vec!["paper-circle"],
                newton_from_cone: false,
                resolutions: vec![(25, 13), (50, 26), (100, 52)],
                scaling: vec![32, 45, 64, 90, 128, 200],
                scaling_repeats: 1,
                fmu_instances: 2,
                warm_steps: 6,
                unchanged_steps: 200,
            }
        } else {
            Mode {
                quick,
                repeats: 5,
                cg_cap: 10_000,
                paper_cap: 40_000,
                scenes: vec!["paper-circle", "paper-ellipse"],
                newton_from_cone: true,
                resolutions: vec![(25, 13), (50, 26), (100, 52), (200, 104)],
                scaling: vec![32, 45, 64, 90, 128, 180, 256, 316],
                scaling_repeats: 3,
                fmu_instances: 5,
                warm_steps: 20,
                unchanged_steps: 1000,
            }
        };
        mode.repeats = env_usize("CODEND_BENCH_REPEATS", mode.repeats).max(1);
        mode.cg_cap = env_usize("CODEND_BENCH_CG_ITERATIONS", mode.cg_cap);
        mode.paper_cap = env_usize("CODEND_BENCH_PAPER_CG_ITERATIONS", mode.paper_cap);
        if let Ok(names) = std::env::var("CODEND_BENCH_SCENES") {
            let chosen: Vec<&'static str> = ["paper-circle", "paper-ellipse"]
                .into_iter()
                .filter(|n| names.split(',').any(|m| m.trim() == *n))
                .collect();
            if !chosen.is_empty() {
                mode.scenes = chosen;
            }
        }
        mode
    }
}

fn main() {
    if let Ok(kind) = std::env::var("CODEND_BENCH_MEMORY_CHILD") {
        memory_child(&kind);
    }
    let mode = Mode::from_env();
    let started = Instant::now();
    let mut md = String::new();
    let mut body = String::new();
    let mut headline = Vec::new();

    fmu_section(&mut body, &mode);
    profile_section(&mut body, &mode);
    let mut scenes = String::new();
    for name in &mode.scenes {
        scene_section(&mut scenes, &mut headline, name, &mode);
    }
    resolution_section(&mut body, &mode);
    scaling_section(&mut body, &mode);

    writeln!(
        md,
        "## Work-precision: run time against error\n\n\
         Command: `{}cargo bench --bench work_precision` ({} mode{}). Times are wall-clock \
         seconds on one thread from the start of the work a user would wait for; errors are \
         against a reference equilibrium at 1e-11 N. Each method runs once to 1e-10 N and the \
         iterate at which its residual first reaches each tolerance is the answer a solve with \
         that tolerance returns (the iterates do not depend on the tolerance), so one run gives \
         the whole curve; the bookkeeping time (copying that iterate, computing its outputs) is \
         subtracted. Before each warm run the solver state of a solved scene (workspace and \
         lagged factorisation) is re-created, and the start is guessed exactly as \
         `Scene::update` does (checked below against `Scene::update` itself).\n",
        if mode.quick {
            "CODEND_BENCH_QUICK=1 "
        } else {
            ""
        },
        if mode.quick { "quick" } else { "full" },
        if mode.quick {
            ": circle only, small caps, few repeats — the numbers are indicative"
        } else {
            ""
        },
    )
    .unwrap();
    writeln!(
        md,
        "### Time to the default tolerance (1e-6 N)\n\n\
         | scene | start | method | time s | iterations | cod-end error m | × Newton |\n\
         |---|---|---|---|---|---|---|\n{}\n",
        headline.join("\n")
    )
    .unwrap();
    md.push_str(&scenes);
    md.push_str(&body);
    writeln!(
        md,
        "\nWhole work-precision run: {:.1} s; peak memory of the benchmark process {:.0} MB.\n",
        started.elapsed().as_secs_f64(),
        proc_status_kb("VmHWM").unwrap_or(0) as f64 / 1024.0
    )
    .unwrap();
    print!("{md}");
    std::fs::write(common::markdown_dir().join("work-precision.md"), &md).expect("write markdown");
}
