//! Towing scenarios: nets, load models and smooth input paths of a trawl co-simulation, and
//! the per-step statistics of running one through `Scene::update`.

use codend::model::LoadModel;
use codend::net::{CodendSpec, Opening};
use codend::scene::{
    CatchSettings, FollowerMethod, Inputs, NetSource, Scene, SceneConfig, SolveReport,
    SolverSettings, StepMethod, Symmetry,
};
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::time::Instant;

/// The nets of the benchmark (both with the ellipse 0.8 × 0.4 m of the issue).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Net {
    /// 50 × 26 meshes of 0.1 m (2,601 knots).
    Small,
    /// The paper's 100 × 52 meshes of 0.05 m (10,401 knots).
    Paper,
}

impl Net {
    fn spec(self) -> CodendSpec {
        match self {
            Net::Small => CodendSpec {
                meshes_around: 50,
                meshes_along: 26,
                mesh_side: 0.1,
            },
            Net::Paper => CodendSpec::paper(),
        }
    }
    fn label(self) -> &'static str {
        match self {
            Net::Small => "50×26",
            Net::Paper => "paper 100×52",
        }
    }
}

/// Load models of the benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Loads {
    /// The paper's dead loads.
    Paper,
    /// Morison drag per twine.
    Morison,
    /// Morison drag and a catch (the path sets the blocked meshes).
    MorisonCatch,
}

impl Loads {
    fn label(self) -> &'static str {
        match self {
            Loads::Paper => "paper (dead)",
            Loads::Morison => "Morison",
            Loads::MorisonCatch => "Morison + catch",
        }
    }
}

/// A smooth path of inputs in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// Speed 1 ± 0.5 m/s (period 20 s), yaw ±10° (31.4 s), a and b ± 3 % (12.6 s, 14 s):
    /// per 0.1 s at most 1.6 % speed, 0.2° yaw, 0.15 % opening (the class).
    Towing,
    /// Yaw 0 → +30° → −30° → 0 (period 60 s, ≤ 0.31° per 0.1 s) at 1.2 m/s, a, b ± 2 %.
    Turn,
    /// Speed 2 m/s → 0.05 m/s (half-cosine over 40 s), opening −4 %, yaw drifting to 3°.
    HaulBack,
    /// Blocked meshes 0 → 10 (half-cosine over 30 s) while towing as in `Towing`.
    CatchGrowth,
}

impl Path {
    fn label(self) -> &'static str {
        match self {
            Path::Towing => "towing",
            Path::Turn => "turn ±30°",
            Path::HaulBack => "haul-back 2 → 0.05 m/s",
            Path::CatchGrowth => "catch 0 → 10 meshes",
        }
    }

    /// Inputs at time `t` (s) for an opening of semi-axes (a0, b0).
    pub fn inputs(self, t: f64, a0: f64, b0: f64) -> Inputs {
        let wave = |period: f64, phase: f64| (2.0 * PI * t / period + phase).sin();
        let ramp = |duration: f64| 0.5 - 0.5 * (PI * (t / duration).clamp(0.0, 1.0)).cos();
        let (speed, yaw_deg, a, b, blocked) = match self {
            Path::Towing => (
                1.0 + 0.5 * wave(20.0, 0.0),
                10.0 * wave(31.4, 0.0),
                a0 * (1.0 + 0.03 * wave(12.6, 0.0)),
                b0 * (1.0 + 0.03 * wave(14.0, 1.0)),
                0.0,
            ),
            Path::Turn => (
                1.2,
                30.0 * wave(60.0, 0.0),
                a0 * (1.0 + 0.02 * wave(15.0, 0.0)),
                b0 * (1.0 + 0.02 * wave(17.0, 1.0)),
                0.0,
            ),
            Path::HaulBack => (
                2.0 - 1.95 * ramp(40.0),
                3.0 * ramp(40.0),
                a0 * (1.0 - 0.04 * ramp(40.0)),
                b0 * (1.0 - 0.04 * ramp(40.0)),
                0.0,
            ),
            Path::CatchGrowth => (
                1.0 + 0.5 * wave(20.0, 0.0),
                10.0 * wave(31.4, 0.0),
                a0 * (1.0 + 0.03 * wave(12.6, 0.0)),
                b0 * (1.0 + 0.03 * wave(14.0, 1.0)),
                10.0 * ramp(30.0),
            ),
        };
        let yaw = yaw_deg.to_radians();
        Inputs {
            flow: Vector3::new(speed * yaw.cos(), speed * yaw.sin(), 0.0),
            opening_a: a,
            opening_b: b,
            blocked_meshes: blocked,
        }
    }
}

/// The mirror reduction of the runs: `CODEND_TOWING_SYMMETRY=off` solves the full net (the
/// baseline of the reduction), else the default.
fn symmetry() -> Symmetry {
    match std::env::var("CODEND_TOWING_SYMMETRY").as_deref() {
        Ok("off") => Symmetry::Off,
        _ => Symmetry::Auto,
    }
}

/// One scenario: a net, a load model, a path, a communication step and a duration.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub net: Net,
    pub loads: Loads,
    pub path: Path,
    /// Communication step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Warm-step method (the baseline is the previous one, `Minimise`).
    pub method: StepMethod,
}

/// The scenarios of one net (quick mode: shorter runs).
pub fn scenarios(net: Net, quick: bool, method: StepMethod) -> Vec<Scenario> {
    let s = |loads, path, dt, duration: f64| Scenario {
        net,
        loads,
        path,
        dt,
        duration: if quick { duration.min(10.0) } else { duration },
        method,
    };
    vec![
        s(Loads::Paper, Path::Towing, 0.1, 30.0),
        s(Loads::Paper, Path::Towing, 0.01, 5.0),
        s(Loads::Morison, Path::Towing, 0.1, 30.0),
        s(Loads::Morison, Path::Towing, 0.01, 5.0),
        s(Loads::Paper, Path::Turn, 0.1, 60.0),
        s(Loads::Morison, Path::Turn, 0.1, 60.0),
        s(Loads::Paper, Path::HaulBack, 0.1, 40.0),
        s(Loads::Morison, Path::HaulBack, 0.1, 40.0),
        s(Loads::MorisonCatch, Path::CatchGrowth, 0.1, 30.0),
    ]
}

/// Single large changes inside one step, under Morison drag: 10° yaw (with 8° and 12°),
/// +5 % opening, +30 % speed (the targets), and the dead-load 2° yaw and +2 % opening
/// it names.
pub fn single_changes(net: Net, method: StepMethod) -> Vec<(&'static str, Scenario)> {
    let s = |loads| Scenario {
        net,
        loads,
        path: Path::Towing,
        dt: 0.1,
        duration: 0.0,
        method,
    };
    vec![
        ("yaw 2°", s(Loads::Paper)),
        ("opening +2 %", s(Loads::Paper)),
        // Beside 10°, 8° and 12°: on the paper net these steps are chaotic (from 5 to 30 s and
        // 1 to 7 sub-steps with rounding-level changes of the code), one angle alone says little.
        ("yaw 8°", s(Loads::Morison)),
        ("yaw 10°", s(Loads::Morison)),
        ("yaw 12°", s(Loads::Morison)),
        ("opening +5 %", s(Loads::Morison)),
        ("speed +30 %", s(Loads::Morison)),
    ]
}

/// Per-step statistics of one run.
pub struct Run {
    name: String,
    /// Communication step, s.
    dt: f64,
    steps: usize,
    planned: usize,
    seconds: Vec<f64>,
    reports: Vec<SolveReport>,
    failures: usize,
    first_failure: Option<String>,
}

fn percentile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = ((s.len() - 1) as f64 * q).round() as usize;
    s[i]
}

fn ms(s: f64) -> String {
    if !s.is_finite() {
        "-".into()
    } else if s < 0.01 {
        format!("{:.2}", s * 1e3)
    } else {
        format!("{:.1}", s * 1e3)
    }
}

impl Scenario {
    /// "50×26, Morison, towing, 10 Hz".
    pub fn name(&self) -> String {
        format!(
            "{}, {}, {}, {:.0} Hz{}{}",
            self.net.label(),
            self.loads.label(),
            self.path.label(),
            1.0 / self.dt,
            match self.method {
                StepMethod::PredictorCorrector => "",
                StepMethod::Minimise => " — previous method",
            },
            match symmetry() {
                Symmetry::Auto => "",
                Symmetry::Off => " — full net",
            }
        )
    }

    /// What the paths are.
    pub fn legend() -> &'static str {
        "Paths: **towing** speed 1 ± 0.5 m/s (period 20 s), yaw ±10° (31.4 s), opening a, b ± 3 % \
         (12.6 s, 14 s) — per 0.1 s at most 1.6 % speed, 0.2° yaw, 0.15 % opening; **turn ±30°** \
         yaw 30° sin(2πt/60 s) (≤ 0.31° per 0.1 s) at 1.2 m/s with a, b ± 2 %; **haul-back** speed \
         2 → 0.05 m/s (half-cosine over 40 s) with the opening closing 4 % and the yaw drifting \
         to 3°; **catch** 0 → 10 blocked meshes (half-cosine over 30 s) while towing. Nets: 50×26 \
         meshes of 0.1 m and the paper's 100×52 of 0.05 m, both with the ellipse 0.8 × 0.4 m."
    }

    /// The scene at the path's start (cold, untimed).
    pub fn config(&self) -> SceneConfig {
        let start = self.path.inputs(0.0, 0.8, 0.4);
        SceneConfig {
            net: NetSource::Codend(self.net.spec()),
            opening: Opening::Ellipse {
                a: start.opening_a,
                b: start.opening_b,
            },
            loads: match self.loads {
                Loads::Paper => LoadModel::paper(),
                Loads::Morison | Loads::MorisonCatch => LoadModel::morison(),
            },
            flow: start.flow.into(),
            catch: CatchSettings {
                blocked_meshes: start.blocked_meshes,
                ..Default::default()
            },
            solver: SolverSettings {
                step_method: self.method,
                symmetry: symmetry(),
                // The previous method whole: its minimisation path under loads that follow the
                // net was the fixed point and Newton–Krylov.
                follower_method: match self.method {
                    StepMethod::Minimise => FollowerMethod::NewtonKrylov,
                    _ => FollowerMethod::default(),
                },
                ..Default::default()
            },
            ..Default::default()
        }
    }

    /// Steps the scene through the path; stops after `budget` seconds of stepping or
    /// `max_steps` steps.
    pub fn run(&self, budget: f64, max_steps: usize) -> Run {
        let mut scene = Scene::new(&self.config(), None).expect("cold start of the path");
        let planned = (self.duration / self.dt).round() as usize;
        let mut run = Run {
            name: self.name(),
            dt: self.dt,
            steps: 0,
            planned,
            seconds: Vec::with_capacity(planned),
            reports: Vec::with_capacity(planned),
            failures: 0,
            first_failure: None,
        };
        let started = Instant::now();
        for k in 1..=planned.min(max_steps) {
            let inputs = self.path.inputs(k as f64 * self.dt, 0.8, 0.4);
            let t = Instant::now();
            let result = scene.update_at(inputs, k as f64 * self.dt, &mut |_| {});
            run.seconds.push(t.elapsed().as_secs_f64());
            run.reports.push(scene.last_report());
            run.steps = k;
            if let Err(e) = result {
                run.failures += 1;
                run.first_failure
                    .get_or_insert_with(|| format!("t = {:.2} s: {e}", k as f64 * self.dt));
            }
            if started.elapsed().as_secs_f64() > budget {
                break;
            }
        }
        run
    }

    /// One large change from the equilibrium at (1, 0, 0) m/s: the row of the single-step table.
    pub fn single_step_row(&self, change: &str) -> String {
        let mut config = self.config();
        config.flow = [1.0, 0.0, 0.0];
        config.opening = Opening::Ellipse { a: 0.8, b: 0.4 };
        let mut scene = Scene::new(&config, None).expect("cold start");
        let base = scene.inputs();
        let target = match change {
            yaw if yaw.starts_with("yaw ") => {
                let deg: f64 = yaw["yaw ".len()..]
                    .trim_end_matches('°')
                    .parse()
                    .expect("a yaw in degrees");
                let y = deg.to_radians();
                Inputs {
                    flow: Vector3::new(y.cos(), y.sin(), 0.0),
                    ..base
                }
            }
            "opening +2 %" | "opening +5 %" => {
                let f = if change == "opening +2 %" { 1.02 } else { 1.05 };
                Inputs {
                    opening_a: base.opening_a * f,
                    opening_b: base.opening_b * f,
                    ..base
                }
            }
            "speed +30 %" => Inputs {
                flow: base.flow * 1.3,
                ..base
            },
            other => panic!("unknown change {other}"),
        };
        let t = Instant::now();
        let result = scene.update(target);
        let seconds = t.elapsed().as_secs_f64();
        let r = scene.last_report();
        format!(
            "| {} | {}{}{} | {change} | {} | {} | {} | {} | {} | {} | {} |",
            self.net.label(),
            self.loads.label(),
            match self.method {
                StepMethod::PredictorCorrector => "",
                StepMethod::Minimise => " — previous method",
            },
            match symmetry() {
                Symmetry::Auto => "",
                Symmetry::Off => " — full net",
            },
            ms(seconds),
            r.iterations,
            r.factorisations,
            r.krylov_products,
            r.load_updates,
            r.substeps,
            match result {
                Ok(_) => format!("converged, {:.1e} N", r.residual),
                Err(e) => format!("**failed**: {e}"),
            }
        )
    }
}

impl Run {
    pub fn table_header() -> &'static str {
        "| scenario | steps | median ms | p95 ms | max ms | real-time × | iterations median / max | factorisations per step | Krylov products per step | chord steps per step | load updates per step | sub-steps max | failed steps |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|"
    }

    pub fn single_header() -> &'static str {
        "| net | loads | change | time ms | iterations | factorisations | Krylov products | load updates | sub-steps | result |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    }

    pub fn table_row(&self) -> String {
        let median = percentile(&self.seconds, 0.5);
        let dt = self.dt;
        let its: Vec<f64> = self.reports.iter().map(|r| r.iterations as f64).collect();
        let per_step = |f: fn(&SolveReport) -> usize| {
            self.reports.iter().map(f).sum::<usize>() as f64 / self.reports.len().max(1) as f64
        };
        format!(
            "| {} | {}{} | {} | {} | {} | {:.1} | {:.0} / {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {} | {}{} |",
            self.name,
            self.steps,
            if self.steps < self.planned {
                format!(" of {}", self.planned)
            } else {
                String::new()
            },
            ms(median),
            ms(percentile(&self.seconds, 0.95)),
            ms(percentile(&self.seconds, 1.0)),
            dt / median,
            percentile(&its, 0.5),
            percentile(&its, 1.0),
            per_step(|r| r.factorisations),
            per_step(|r| r.krylov_products),
            per_step(|r| r.chord_steps),
            per_step(|r| r.load_updates),
            self.reports.iter().map(|r| r.substeps).max().unwrap_or(0),
            self.failures,
            self.first_failure
                .as_ref()
                .map(|f| format!(" (first: {f})"))
                .unwrap_or_default()
        )
    }
}
