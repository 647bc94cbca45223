//! FMU-level timings, through the exported FMI functions in-process (driven by the C-ABI tests'
//! master, `tests/fmi_master`, without a logger): an instance's cold initialisation, warm and
//! unchanged `fmi2DoStep`s beside the same through the scene API, and the peak memory of a
//! process holding one instance (measured in a child process of this benchmark,
//! `CODEND_BENCH_MEMORY_CHILD`).

use crate::common::{duration, median, proc_status_kb};
use crate::fmi_master::Fmu;
use crate::{Mode, FLOW_CHANGE};
use codend::fmi::types::fmi2Status::fmi2OK;
use codend::scene::{Inputs, Scene, SceneConfig, SolveReport};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

/// Setup and initialisation; returns the time of `fmi2ExitInitializationMode`, s.
fn init(fmu: &Fmu) -> f64 {
    fmu.enter();
    let t = Instant::now();
    let status = fmu.try_exit();
    let seconds = t.elapsed().as_secs_f64();
    assert_eq!(status, fmi2OK, "fmi2ExitInitializationMode");
    seconds
}

/// One step of 0.1 s; returns its time, s.
fn step(fmu: &Fmu, t: f64) -> f64 {
    let start = Instant::now();
    let status = fmu.step_without_rollback(t, 0.1);
    let seconds = start.elapsed().as_secs_f64();
    assert_eq!(status, fmi2OK, "fmi2DoStep at t = {t}");
    seconds
}

/// One FMU instance: initialise, warm steps alternating the flow by 5 %, unchanged steps.
fn fmu_life(warm_steps: usize, unchanged_steps: usize) -> (f64, Vec<f64>, Vec<f64>, i32) {
    let fmu = Fmu::without_logger(c"bench");
    let cold = init(&fmu);
    let mut t = 0.0;
    let mut warm = Vec::new();
    for i in 0..warm_steps {
        let speed = if i % 2 == 0 { FLOW_CHANGE } else { 1.0 };
        assert_eq!(fmu.set_real(&[("flow.x", speed)]), fmi2OK, "set flow.x");
        warm.push(step(&fmu, t));
        t += 0.1;
    }
    let iterations = fmu.int("solver.iterations");
    let mut unchanged = Vec::new();
    for _ in 0..unchanged_steps {
        unchanged.push(step(&fmu, t));
        t += 0.1;
    }
    (cold, warm, unchanged, iterations)
}

/// In a child process (`CODEND_BENCH_MEMORY_CHILD`): one FMU instance's life, then the peak
/// resident set; `baseline`: the same process without an instance.
pub fn memory_child(kind: &str) -> ! {
    if kind != "baseline" {
        let _ = fmu_life(4, 10);
    }
    println!("VmHWM {}", proc_status_kb("VmHWM").unwrap_or(0));
    std::process::exit(0);
}

fn child_peak_kb(kind: &str) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let out = std::process::Command::new(exe)
        .env("CODEND_BENCH_MEMORY_CHILD", kind)
        .output()
        .ok()?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM ")?.trim().parse().ok())
}

pub fn fmu_section(md: &mut String, mode: &Mode) {
    let mut cold = Vec::new();
    let mut first = Vec::new();
    let mut warm = Vec::new();
    let mut unchanged = Vec::new();
    let mut iterations = 0;
    for _ in 0..mode.fmu_instances {
        let (c, w, u, it) = fmu_life(mode.warm_steps, mode.unchanged_steps);
        cold.push(c);
        first.push(w[0]);
        warm.extend_from_slice(&w[1..]);
        unchanged.extend(u);
        iterations = it;
    }
    // The same through the scene API.
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let mut scene_cold = Vec::new();
    let mut scene_first = Vec::new();
    let mut scene_warm = Vec::new();
    let mut scene_unchanged = Vec::new();
    let mut reports = (None, None, None);
    for _ in 0..mode.fmu_instances {
        let t = Instant::now();
        let mut scene = Scene::new(&config, None).expect("paper circle solves");
        scene_cold.push(t.elapsed().as_secs_f64());
        reports.0 = Some(scene.last_report());
        let base = scene.inputs();
        for i in 0..mode.warm_steps {
            let speed = if i % 2 == 0 { FLOW_CHANGE } else { 1.0 };
            let t = Instant::now();
            let report = scene
                .update(Inputs {
                    flow: Vector3::new(speed, 0.0, 0.0),
                    ..base
                })
                .expect("warm step");
            let seconds = t.elapsed().as_secs_f64();
            if i == 0 {
                scene_first.push(seconds);
                reports.1 = Some(report);
            } else {
                scene_warm.push(seconds);
                reports.2 = Some(report);
            }
        }
        let inputs = scene.inputs();
        for _ in 0..mode.unchanged_steps {
            let t = Instant::now();
            scene.update(inputs).expect("unchanged");
            scene_unchanged.push(t.elapsed().as_secs_f64());
        }
    }
    let baseline = child_peak_kb("baseline");
    let peak = child_peak_kb("instance");
    let memory = match (peak, baseline) {
        (Some(p), Some(b)) => format!(
            "{:.1} MB peak resident set of a process holding one initialised instance after \
             warm steps (VmHWM; {:.1} MB of it is the process without an instance)",
            p as f64 / 1024.0,
            b as f64 / 1024.0
        ),
        _ => "not measured (no /proc/self/status)".into(),
    };
    let counts = |r: Option<SolveReport>| {
        r.map_or("-".into(), |r| {
            format!("{} it, {} fact.", r.iterations, r.factorisations)
        })
    };
    let target = |value: f64, limit: f64| if value < limit { "met" } else { "**missed**" };
    let min = |v: &[f64]| duration(v.iter().copied().fold(f64::INFINITY, f64::min));
    let (c, f, w, u) = (
        median(cold.clone()),
        median(first.clone()),
        median(warm.clone()),
        median(unchanged.clone()),
    );
    let peak_mb = peak.map_or(f64::NAN, |p| p as f64 / 1024.0);
    writeln!(
        md,
        "## FMU-level timings (paper-circle, 10,401 nodes, default tolerance 1e-6 N)\n\n\
         Through the exported FMI functions called in-process (as a master calls the shared \
         library; no logger), {} instances: cold = `fmi2ExitInitializationMode` (builds the \
         net, the sector guess and the first equilibrium); warm = `fmi2DoStep` after `flow.x` \
         changed by 5 % (alternating 1.05 and 1 m/s, {} steps per instance; the last reported \
         {iterations} solver iterations), the first step after initialisation apart (it has a \
         factorisation to reuse only if the initial solve needed a Newton step); unchanged = \
         `fmi2DoStep` with the same inputs ({} steps per instance). Medians; the scene API alone \
         (`Scene::new`, `Scene::update`) beside it, with its solver counts.\n\n\
         | | FMU median | FMU min | Scene API median | Scene API solver | target (issue 4) | |\n\
         |---|---|---|---|---|---|---|\n\
         | cold solve | {} | {} | {} | {} | < 0.1 s | {} |\n\
         | first warm step, flow +5 % | {} | {} | {} | {} | < 5 ms | {} |\n\
         | later warm steps, flow ±5 % | {} | {} | {} | {} | < 5 ms | {} |\n\
         | unchanged step | {} | {} | {} | 0 it | < 10 µs | {} |\n\
         | peak memory | {peak_mb:.1} MB | | | | < 100 MB | {} |\n\n\
         Memory: {memory}.\n",
        mode.fmu_instances,
        mode.warm_steps,
        mode.unchanged_steps,
        duration(c),
        min(&cold),
        duration(median(scene_cold)),
        counts(reports.0),
        target(c, 0.1),
        duration(f),
        min(&first),
        duration(median(scene_first)),
        counts(reports.1),
        target(f, 5e-3),
        duration(w),
        min(&warm),
        duration(median(scene_warm)),
        counts(reports.2),
        target(w, 5e-3),
        duration(u),
        min(&unchanged),
        duration(median(scene_unchanged)),
        target(u, 10e-6),
        target(peak_mb, 100.0),
    )
    .unwrap();
}
