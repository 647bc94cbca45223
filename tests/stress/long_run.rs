//! The long run of the stress suite: 10,000 steps with slowly varying inputs, checked for
//! drift (back at the start inputs: the same equilibrium as a fresh solve), heap growth (a
//! per-thread count of live bytes) and step-time growth (thread CPU time).

use super::name;
use super::support::*;
use codend::net::CodendSpec;
use codend::scene::Inputs;
use Expect::Converges;

/// `steps` steps through a cycle of 1,000 steps: speed 1 ± 0.3 m/s, and with `varied` also the
/// yaw (0 … 5°) and the opening (breathing between a 0.9 × 0.7 and a 0.7 × 0.9 m ellipse); the
/// last step is back at the start inputs.
pub fn long_run(spec: CodendSpec, steps: usize, varied: bool) {
    let net = name(&spec);
    let mut scene = build(&config(spec, circle(0.8), axial(1.0)), Converges, &net).unwrap();
    let start = scene.inputs();
    let (amplitude, yaw) = if varied { (0.1, 2.5) } else { (0.0, 0.0) };
    let inputs_at = |k: usize| {
        let phase = 2.0 * std::f64::consts::PI * (k % 1000) as f64 / 1000.0;
        Inputs {
            flow: yawed(1.0 + 0.3 * phase.sin(), yaw * (1.0 - phase.cos())),
            opening_a: 0.8 + amplitude * (2.0 * phase).sin(),
            opening_b: 0.8 - amplitude * (2.0 * phase).sin(),
            ..start
        }
    };
    let mut cpu = Vec::with_capacity(steps);
    let (mut live_at_1000, rss_before) = (0, resident_bytes());
    let wall = std::time::Instant::now();
    let mut worst = 0usize;
    for k in 1..=steps {
        let target = if k == steps { start } else { inputs_at(k) };
        let before = scene.state().clone();
        let t = thread_cpu_seconds();
        let s = step(&mut scene, target);
        cpu.push(thread_cpu_seconds() - t);
        let what = format!("{net} long run, step {k}");
        check_step(&scene, &before, &target, &s, Converges, &what);
        worst = worst.max(s.max_iteration);
        drop(before);
        if k == 1000 {
            live_at_1000 = live_bytes();
        }
    }
    let growth = live_bytes() - live_at_1000;
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (first, last) = (median(&cpu[..1000]), median(&cpu[steps - 1000..]));
    // The process RSS counts every test thread's nets (they run in parallel): printed, not
    // asserted; the per-thread heap count below is the memory check.
    let rss = match (rss_before, resident_bytes()) {
        (Some(a), Some(b)) => format!("{:+.1} MB", (b as f64 - a as f64) / 1e6),
        _ => "n/a".into(),
    };
    println!(
        "{:8.3} s  {net} long run of {steps} steps: median step {:.3} ms → {:.3} ms (thread CPU), \
         most iterations in a solve {worst}, live heap {growth:+} B after step 1000, \
         process RSS {rss}",
        wall.elapsed().as_secs_f64(),
        first * 1e3,
        last * 1e3
    );
    // The cycle repeats every 1,000 steps, so the first and last 1,000 do the same work; a
    // growing structure would slow the last ones steadily. 2× leaves room for cache effects.
    assert!(
        last <= 2.0 * first,
        "{net}: median step time {first:e} s → {last:e} s"
    );
    // Per-thread count of live heap bytes: the workspaces are allocated once; 64 KiB is the
    // slack for allocator-internal and lazily grown buffers, against 9,000 steps of any leak.
    assert!(
        growth.abs() <= 64 * 1024,
        "{net}: live heap grew by {growth} B over the run"
    );
    // Back at the start inputs: the same equilibrium as a fresh solve.
    let fresh = build(&config(spec, circle(0.8), axial(1.0)), Converges, &net).unwrap();
    check_same_equilibrium(&scene, &fresh, |p| p, &format!("{net} after {steps} steps"));
}
