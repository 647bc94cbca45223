//! The scaling section: the cold solve (`Scene::new`, split into net + initial guess and the
//! Newton solve) and one warm step (`Scene::update`) on ever larger nets of the resolution
//! study's family, with the exponents of least-squares fits of log time against log nodes, its
//! table and plot.

use crate::common;
use crate::common::median;
use crate::common::plot::{self, Marker, Panel, Series, PALETTE};
use crate::resolution::scaled_config;
use crate::tables::sci;
use crate::{Mode, FLOW_CHANGE, PAPER_MESHES_ALONG, PAPER_MESHES_AROUND};
use codend::scene::{Inputs, Scene};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

pub fn scaling_section(md: &mut String, mode: &Mode) {
    let mut rows = String::new();
    let mut total = Vec::new();
    let mut solve = Vec::new();
    let mut step = Vec::new();
    for &n in &mode.scaling {
        let m =
            ((PAPER_MESHES_ALONG as f64 / PAPER_MESHES_AROUND as f64) * n as f64).round() as usize;
        let config = scaled_config(n, m);
        let mut times = Vec::new();
        let mut solves = Vec::new();
        let mut steps = Vec::new();
        let mut last = None;
        for _ in 0..mode.scaling_repeats {
            let t = Instant::now();
            let mut scene = Scene::new(&config, None).expect("scaled net solves");
            times.push(t.elapsed().as_secs_f64());
            let cold = scene.last_report();
            solves.push(cold.seconds);
            let inputs = Inputs {
                flow: Vector3::new(FLOW_CHANGE * config.flow[0], 0.0, 0.0),
                ..scene.inputs()
            };
            let t = Instant::now();
            let warm = scene.update(inputs).expect("warm step");
            steps.push(t.elapsed().as_secs_f64());
            last = Some((scene, cold, warm));
        }
        let (scene, r, w) = last.expect("ran");
        let nodes = scene.net().nodes.len();
        let (t, s, u) = (median(times), median(solves), median(steps));
        eprintln!("scaling {n}×{m}: {nodes} nodes, {t:.3} s");
        total.push((nodes as f64, t));
        solve.push((nodes as f64, s));
        step.push((nodes as f64, u));
        writeln!(
            rows,
            "| {n}×{m} | {nodes} | {} | {:.4} | {:.4} | {:.4} | {} / {} | {} | {:.4} | {} / {} |",
            3 * scene.net().free_count(),
            t,
            t - s,
            s,
            r.iterations,
            r.factorisations,
            sci(r.residual),
            u,
            w.iterations,
            w.factorisations,
        )
        .unwrap();
    }
    let fit = |v: &[(f64, f64)]| {
        let pts: Vec<(f64, f64)> = v.iter().map(|(n, t)| (n.log10(), t.log10())).collect();
        let k = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let slope = sxy / sxx;
        (slope, my - slope * mx)
    };
    let guess: Vec<(f64, f64)> = total
        .iter()
        .zip(&solve)
        .map(|(t, s)| (t.0, (t.1 - s.1).max(1e-6)))
        .collect();
    let (p_total, c_total) = fit(&total);
    let (p_solve, c_solve) = fit(&solve);
    let (p_guess, c_guess) = fit(&guess);
    let (p_step, c_step) = fit(&step);
    let line = |p: f64, c: f64| {
        let (a, b) = (total[0].0, total[total.len() - 1].0);
        vec![
            (a, 10f64.powf(c + p * a.log10())),
            (b, 10f64.powf(c + p * b.log10())),
        ]
    };
    let light = |c: plot::RGBColor| {
        plot::RGBColor(
            ((c.0 as u16 + 2 * 255) / 3) as u8,
            ((c.1 as u16 + 2 * 255) / 3) as u8,
            ((c.2 as u16 + 2 * 255) / 3) as u8,
        )
    };
    let mut series = Vec::new();
    for (label, color, marker, points, (p, c)) in [
        (
            "cold solve (Scene::new)",
            PALETTE[0],
            Marker::Circle,
            &total,
            (p_total, c_total),
        ),
        (
            "of which Newton solve",
            PALETTE[1],
            Marker::Square,
            &solve,
            (p_solve, c_solve),
        ),
        (
            "of which net + initial guess",
            PALETTE[2],
            Marker::Triangle,
            &guess,
            (p_guess, c_guess),
        ),
        (
            "then a warm step, flow +5 % (Scene::update)",
            PALETTE[4],
            Marker::Circle,
            &step,
            (p_step, c_step),
        ),
    ] {
        series.push(Series {
            label: label.into(),
            color,
            marker,
            points: points.clone(),
            end: None,
            highlight: None,
        });
        series.push(Series {
            label: format!("  fit: ∝ nodes^{p:.2}"),
            color: light(color),
            marker: Marker::None,
            points: line(p, c),
            end: None,
            highlight: None,
        });
    }
    let slope = |v: &[(f64, f64)]| {
        let (a, b) = (v[v.len() - 2], v[v.len() - 1]);
        (b.1 / a.1).log10() / (b.0 / a.0).log10()
    };
    let (q_total, q_solve, q_guess, q_step) =
        (slope(&total), slope(&solve), slope(&guess), slope(&step));
    let name = "scaling.png";
    plot::write_log_log(
        &common::plot_dir().join(name),
        &format!(
            "Cold solve and a warm step vs net size (circle, 1e-6 N){}",
            if mode.quick { " — quick mode" } else { "" }
        ),
        &[Panel {
            title: "log-log, least-squares fit".into(),
            x_label: "nodes".into(),
            y_label: "wall time, s".into(),
            series,
        }],
        1,
        (1000, 600),
    )
    .expect("scaling plot");
    writeln!(
        md,
        "## Scaling: cold solve time against node count\n\n![scaling](docs/bench/{name})\n\n\
         The circle net of the resolution study at N × round(0.52 N) meshes, solved cold by \
         `Scene::new` at the default tolerance (1e-6 N), then moved by one warm step (flow +5 %, \
         `Scene::update`); medians of {} runs. \"net + guess\" is building the net and the \
         sector initial guess (`Scene::new` minus its solve), \"solve\" the Newton solve \
         (symbolic analysis included). When the guess already meets the tolerance (0 \
         iterations) the cold solve measures the guess alone; the warm step, which then has no \
         factorisation to reuse, shows how one Newton step (one numeric factorisation) scales. \
         Fitted exponents (least squares on log time vs log nodes): cold solve \
         **{p_total:.2}**, Newton solve **{p_solve:.2}**, net + guess **{p_guess:.2}**, warm \
         step **{p_step:.2}**; between the two largest nets: {q_total:.2}, {q_solve:.2}, \
         {q_guess:.2} and {q_step:.2}.\n\n\
         | mesh | nodes | unknowns | cold s | net + guess s | solve s | iterations / factorisations | residual N | warm step s | iterations / factorisations |\n\
         |---|---|---|---|---|---|---|---|---|---|\n{rows}",
        mode.scaling_repeats
    )
    .unwrap();
}
