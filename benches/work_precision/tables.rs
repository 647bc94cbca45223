//! Tables and plots of the work-precision sections: the markdown rows of a method (one row per
//! iterate that first meets a run of tolerances), a case's table, and the log-log plot of time
//! against cod-end error for the cases of one scene.

use crate::common;
use crate::common::plot::{self, Marker, Panel, Series, PALETTE};
use crate::problem::Answer;
use crate::tracker::Run;
use crate::{DEFAULT_LEVEL, ERROR_FLOOR, LEVELS, TOLERANCES};
use codend::solver::Termination;
use std::fmt::Write as _;

pub fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_finite() {
        format!("{v:.1e}")
    } else {
        "-".into()
    }
}

fn tolerance_range(a: usize, b: usize) -> String {
    if a == b {
        format!("{:.0e}", TOLERANCES[a])
    } else {
        format!("{:.0e} … {:.0e}", TOLERANCES[a], TOLERANCES[b])
    }
}

pub fn stop_reason(run: &Run) -> String {
    match run.termination {
        Termination::MaxIterations => "iteration cap".into(),
        Termination::EnergyStagnation => "the paper's rule".into(),
        t => t.to_string(),
    }
}

/// Rows of one method: consecutive tolerances met by the same iterate are one row.
fn method_rows(md: &mut String, label: &str, run: &Run, reference: &Answer) {
    if run.reached[0].is_none_or(|p| p.iteration > 0) {
        let e = run.start.answer.errors(reference);
        writeln!(
            md,
            "| {label} | (start) | {:.4} | 0 | {} | {} | {} | {} |",
            run.start.seconds,
            sci(e.residual),
            sci(e.codend),
            sci(e.force),
            sci(e.max_stretch)
        )
        .unwrap();
    }
    let mut k = 0;
    while k < LEVELS {
        let Some(p) = run.reached[k] else {
            let e = run.end.answer.errors(reference);
            writeln!(
                md,
                "| {label} | {} | not reached: {} after {} iterations, {:.3} s | | {} | {} | {} | {} |",
                tolerance_range(k, LEVELS - 1),
                stop_reason(run),
                run.end.iteration,
                run.end.seconds,
                sci(e.residual),
                sci(e.codend),
                sci(e.force),
                sci(e.max_stretch)
            )
            .unwrap();
            break;
        };
        let mut last = k;
        while last + 1 < LEVELS && run.reached[last + 1].is_some_and(|q| q.iteration == p.iteration)
        {
            last += 1;
        }
        let e = p.answer.errors(reference);
        writeln!(
            md,
            "| {label} | {} | {:.4} | {} | {} | {} | {} | {} |",
            tolerance_range(k, last),
            p.seconds,
            p.iteration,
            sci(e.residual),
            sci(e.codend),
            sci(e.force),
            sci(e.max_stretch)
        )
        .unwrap();
        k = last + 1;
    }
}

pub struct Case {
    pub title: String,
    pub short: &'static str,
    pub runs: Vec<(String, Run)>,
    pub reference: Answer,
}

pub fn case_table(md: &mut String, case: &Case) {
    writeln!(
        md,
        "#### {}\n\n| method | tolerance N | time s | iterations | residual N | cod-end error m | opening-force error N | max-stretch error |\n|---|---|---|---|---|---|---|---|",
        case.title
    )
    .unwrap();
    for (label, run) in &case.runs {
        method_rows(md, label, run, &case.reference);
    }
    writeln!(md).unwrap();
}

/// A method's curve: (cod-end error, time) at each distinct iterate reaching a tolerance, and
/// the stopping point if it never reached the smallest tolerance.
fn curve(run: &Run, reference: &Answer, label: &str, color: usize, marker: Marker) -> Series {
    let mut points = Vec::new();
    let mut last_iteration = None;
    for p in run.reached.iter().flatten() {
        if Some(p.iteration) == last_iteration {
            continue;
        }
        last_iteration = Some(p.iteration);
        let e = p.answer.errors(reference).codend.max(ERROR_FLOOR);
        points.push((e, p.seconds.max(1e-6)));
    }
    let end = run.reached[LEVELS - 1].is_none().then(|| {
        (
            run.end.answer.errors(reference).codend.max(ERROR_FLOOR),
            run.end.seconds.max(1e-6),
        )
    });
    let highlight = run.reached[DEFAULT_LEVEL].map(|p| {
        (
            p.answer.errors(reference).codend.max(ERROR_FLOOR),
            p.seconds.max(1e-6),
        )
    });
    Series {
        label: label.to_string(),
        color: PALETTE[color % PALETTE.len()],
        marker,
        points,
        end,
        highlight,
    }
}

pub const MARKERS: [Marker; 3] = [Marker::Circle, Marker::Square, Marker::Triangle];

pub fn work_precision_plot(scene: &str, cases: &[Case], quick: bool) -> String {
    let panels: Vec<Panel> = cases
        .iter()
        .map(|case| Panel {
            title: case.short.to_string(),
            x_label: "cod-end position error vs reference, m".into(),
            y_label: "wall time, s".into(),
            series: case
                .runs
                .iter()
                .enumerate()
                .map(|(i, (label, run))| curve(run, &case.reference, label, i, MARKERS[i % 3]))
                .collect(),
        })
        .collect();
    let name = format!("work-precision-{scene}.png");
    let title = format!(
        "{scene}: time against cod-end error as the tolerance tightens 1e-1 … 1e-10 N (ring: 1e-6 N; ×: stopped by the cap; errors < {ERROR_FLOOR:.0e} m drawn at it){}",
        if quick { " — quick mode" } else { "" }
    );
    plot::write_log_log(
        &common::plot_dir().join(&name),
        &title,
        &panels,
        cases.len(),
        (620, 520),
    )
    .expect("work-precision plot");
    name
}
