//! Initial configuration of a generated cod-end: the axisymmetric one-sector equilibrium
//! (exact for a circular opening under axial flow), mapped onto the real opening.
//!
//! Why: from the paper's cone Newton needs ~55 iterations on the paper net, each a full sparse
//! factorisation; the one-sector problem has ~200 unknowns and costs well under a millisecond
//! per iteration. Where the opening is not a circle, the sector solution is solved for the
//! circle of the same perimeter and each row is blended from the opening's shape (at x = 0) to
//! the circle, with weight `exp(−x / R)`: the opening's influence fades over about one radius.

use crate::model::{AxisymmetricCodend, CatchRegion, LoadModel, TwineLaw};
use crate::net::{Codend, Opening, CONE_STRETCH};
use crate::solver::{past, Newton, NewtonParams, Objective, SparseHessian};
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::time::Instant;

/// Tolerance of the one-sector solve, N: well below any full-solve tolerance in use, so that the
/// circle's full solve starts at its answer; further digits are the full Newton's job.
const SECTOR_TOLERANCE: f64 = 1e-9;

/// A sector solve that stops above [`SECTOR_TOLERANCE`] but below this, N, still gives the guess.
const GUESS_TOLERANCE: f64 = 1e-7;

/// Most fixed-point passes of the sector problem under loads that follow the net.
const FOLLOWER_SECTOR_PASSES: usize = 200;

struct Sector<'a>(&'a AxisymmetricCodend);

impl Objective for Sector<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        self.0.value_gradient(x, g)
    }
    fn residual(&self, g: &[f64]) -> f64 {
        self.0.max_knot_force(g)
    }
}

impl SparseHessian for Sector<'_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        self.0.pattern()
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.hessian_values(x, values)
    }
}

/// Per-knot axial and radial loads of a load model at `speed` (m/s), N.
pub(super) fn knot_loads(loads: &LoadModel, speed: f64, mesh_side: f64) -> (f64, f64) {
    match *loads {
        LoadModel::Paper {
            drag_per_knot,
            lift_per_knot,
            reference_speed,
        } => {
            let s = (speed / reference_speed).powi(2);
            (drag_per_knot * s, lift_per_knot * s)
        }
        LoadModel::TwineDrag {
            friction_coefficient,
            water_density,
            drag_coefficient,
            twine_diameter,
            lift_per_knot,
            reference_speed,
        } => {
            // Each knot gets half of each of its four twines: two twines' worth.
            let per_twine = 0.5
                * friction_coefficient
                * water_density
                * drag_coefficient
                * twine_diameter
                * mesh_side
                * speed
                * speed;
            (
                2.0 * per_twine,
                lift_per_knot * (speed / reference_speed).powi(2),
            )
        }
        LoadModel::Morison {
            water_density,
            twine_diameter,
            normal_coefficient,
            tangential_coefficient,
        } => {
            // A first estimate for twines at 45° to the flow: along the flow a twine at angle θ
            // gets ½ρD l0 U² (C_n sin³θ + C_t cos³θ); the knot gets two twines' worth. The
            // sector solve then refines it on its own shape (`morison_knot_loads`).
            let per_twine = 0.5
                * water_density
                * twine_diameter
                * mesh_side
                * speed
                * speed
                * (normal_coefficient + tangential_coefficient)
                * 0.5f64.powf(1.5);
            (2.0 * per_twine, 0.0)
        }
    }
}

/// Per-row axial and radial loads per knot (rows 1 … 2M − 1) and the cod-end node's axial
/// load of `loads` on the net placed at `nodes` (flow along +x), N: the sector problem's loads
/// for that shape.
/// Dead loads are not re-evaluated: `dead` (per knot, axial and radial) is added instead.
fn row_loads(
    codend: &Codend,
    loads: &LoadModel,
    catch: Option<(&CatchRegion, f64)>,
    dead: (f64, f64),
    nodes: &[Vector3<f64>],
    speed: f64,
) -> (Vec<[f64; 2]>, f64) {
    let net = &codend.net;
    let n = codend.spec.meshes_around;
    let rows = codend.spec.rows();
    let mut per_node = vec![Vector3::zeros(); nodes.len()];
    let follows = loads.follows_the_net();
    if follows {
        let radial: Vec<Vector3<f64>> = vec![Vector3::zeros(); nodes.len()];
        loads.nodal_loads_at(
            net,
            &radial,
            nodes,
            Vector3::new(speed, 0.0, 0.0),
            &mut per_node,
        );
    }
    if let Some((region, pressure)) = catch {
        region.add_loads(nodes, pressure, &mut per_node);
    }
    let dead = if follows { (0.0, 0.0) } else { dead };
    let per_row = (1..rows)
        .map(|r| {
            let (mut axial, mut outward) = (0.0, 0.0);
            for i in r * n..(r + 1) * n {
                axial += per_node[i].x;
                let out = Vector3::new(0.0, nodes[i].y, nodes[i].z);
                if let Some(out) = out.try_normalize(1e-12) {
                    outward += per_node[i].dot(&out);
                }
            }
            [axial / n as f64 + dead.0, outward / n as f64 + dead.1]
        })
        .collect();
    (per_row, per_node[codend.codend_node].x + dead.0)
}

/// Radius of the sector problem, m: the radius of the circle whose inscribed N-gon has the
/// perimeter of the opening polygon through the row-0 knots, `P / (2N sin(π/N))` (the net's
/// circumference at the opening decides how open its meshes are). Exact for a circle.
fn equivalent_radius(codend: &Codend) -> f64 {
    let points = codend.opening_positions();
    let n = points.len() as f64;
    let perimeter: f64 = (0..points.len())
        .map(|c| (points[(c + 1) % points.len()] - points[c]).norm())
        .sum();
    perimeter / (2.0 * n * (PI / n).sin())
}

/// The initial guess of a diamond cod-end under `law` and dead or follower `loads` at flow
/// speed `speed` (m/s) along its axis, without catch: what a cold solve starts from (the sector
/// solve, by continuation in the law's stiffness where it is stiff for its load, mapped onto
/// the net). Public so that the benchmarks time the library's own guess.
pub fn initial_guess(
    codend: &Codend,
    law: &TwineLaw,
    loads: &LoadModel,
    speed: f64,
) -> Vec<Vector3<f64>> {
    initial_configuration(codend, law, loads, None, speed, None)
}

/// The initial configuration for `codend` under `loads` and the catch pressure `catch`
/// (region, Pa) at flow speed `speed` (m/s); the paper's cone when the sector solve does not
/// converge, or does not by the `deadline`.
pub(crate) fn initial_configuration(
    codend: &Codend,
    law: &TwineLaw,
    loads: &LoadModel,
    catch: Option<(&CatchRegion, f64)>,
    speed: f64,
    deadline: Option<Instant>,
) -> Vec<Vector3<f64>> {
    let spec = codend.spec;
    let radius = equivalent_radius(codend);
    let (axial, radial) = knot_loads(loads, speed, spec.mesh_side);
    if !(axial > 0.0) {
        return codend.cone(CONE_STRETCH);
    }
    let mut problem = AxisymmetricCodend::new(
        spec.meshes_around,
        spec.rows(),
        spec.mesh_side,
        radius,
        law.clone(),
        axial,
        radial,
    );
    let mut z = problem.cone(CONE_STRETCH);
    let Ok(mut newton) = Newton::new(&Sector(&problem)) else {
        return codend.cone(CONE_STRETCH);
    };
    // Never below the rounding floor of a knot force: a knot misplaced by one rounding of its
    // coordinates (ε times the net's extent) pulled by its four twines (k1/l0 each). Below
    // it a stiff law's sector spends its 500 iterations (measured on 20×10 meshes of 0.25 m:
    // stuck at 5e-9 N for k1 = 1e6 N, 3e-8 N for 1e7 N; the floor is 1.2e-8 and 1.2e-7 N).
    let extent = spec.rows() as f64 * spec.mesh_side + radius;
    let floor = 4.0 * f64::EPSILON * law.k[0] / spec.mesh_side * extent;
    let params = NewtonParams {
        tolerance: SECTOR_TOLERANCE.max(floor),
        max_iterations: 500,
        deadline,
        ..Default::default()
    };
    // Loads that follow the net: a fixed point on the sector problem, the per-row loads
    // evaluated on the sector's own shape (each pass about a millisecond on the paper net);
    // for a circle under axial flow its limit is the axisymmetric equilibrium.
    let passes = if loads.follows_the_net() || catch.is_some() {
        FOLLOWER_SECTOR_PASSES
    } else {
        1
    };
    let mut nodes = Vec::new();
    let mut previous: Option<Vec<[f64; 2]>> = None;
    for pass in 0..passes {
        if past(deadline) {
            return codend.cone(CONE_STRETCH);
        }
        if pass > 0 {
            let (rows, codend_load) =
                row_loads(codend, loads, catch, (axial, radial), &nodes, speed);
            if !rows.iter().flatten().all(|v| v.is_finite()) || !codend_load.is_finite() {
                break;
            }
            let change = previous.as_ref().map_or(f64::INFINITY, |p| {
                p.iter()
                    .flatten()
                    .zip(rows.iter().flatten())
                    .fold(0.0, |m, (a, b)| f64::max(m, (a - b).abs()))
            });
            previous = Some(rows.clone());
            problem.row_loads = rows;
            problem.codend_load = codend_load;
            if change <= SECTOR_TOLERANCE {
                break;
            }
        }
        if pass == 0 {
            // A stiff law for its load: from a softer one, tenfold per stage, each stage from
            // the last one's equilibrium (its failure shows in the last solve below).
            for scale in stiffness_path(law, axial) {
                problem.law = scaled_law(law, scale);
                newton.minimise(&mut Sector(&problem), &mut z, &params, |_| {});
            }
            problem.law = law.clone();
        }
        let report = newton.minimise(&mut Sector(&problem), &mut z, &params, |_| {});
        // Rounding can stop the sector a little above its tight tolerance under large loads
        // (Morison: ~12 N on the cod-end node); a guess that good is still a good guess.
        if !(report.termination.converged() || report.residual <= GUESS_TOLERANCE) {
            return codend.cone(CONE_STRETCH);
        }
        nodes = map_to_net(codend, &z, radius);
    }
    nodes
}

/// The stiffness-to-load ratio `k1 / D` (D: axial load per knot) above which the sector is
/// solved by continuation in the law's stiffness. From the cone, the sector's Newton needs
/// more iterations the stiffer the law is for its load (measured on 20×10 meshes of 0.25 m
/// under 0.03 N per knot: k1 = 2777 N 74 iterations, 1e4 N 106, 1e5 N 266, 3e5 N unconverged
/// at 500, 1e6 N stuck at 17 N): a nearly inextensible net moves along curved paths, which
/// straight Newton steps leave. Tenfold stages from this ratio take 36 + 6 iterations at
/// k1 = 2777 N, 36 + 6 + 5 + 3 at 1e5 N, and reach 1e6 and 1e7 N.
const EASY_STIFFNESS_RATIO: f64 = 1e4;

/// Scales of the law for a continuation from a law soft enough for its load to the true one
/// (the last scale, 1, not included), tenfold per stage; empty when the law is easy already.
fn stiffness_path(law: &TwineLaw, axial: f64) -> Vec<f64> {
    let ratio = law.k[0] / axial;
    let mut scales = Vec::new();
    // 30 stages at most (a ratio of 1e34: no law a net is built with).
    let mut scale = (EASY_STIFFNESS_RATIO / ratio).max(1e-30);
    while scale < 1.0 {
        scales.push(scale);
        scale *= 10.0;
    }
    scales
}

/// `law` with every coefficient times `scale` (> 0: a convex law stays convex).
fn scaled_law(law: &TwineLaw, scale: f64) -> TwineLaw {
    TwineLaw {
        k: law.k.iter().map(|k| k * scale).collect(),
    }
}

/// Places knot (r, c) at radius `R_r` along a direction blended from the opening's shape to the
/// circle, then sets the row positions along x so that no twine is stretched more than the
/// sector's twines of the same row (where the shape differs from the circle the lateral chords
/// differ, and keeping the sector's spacing would overstretch some twines by percents).
fn map_to_net(codend: &Codend, z: &[f64], radius: f64) -> Vec<Vector3<f64>> {
    let n = codend.spec.meshes_around;
    let rows = codend.spec.rows();
    let circular = matches!(codend.opening, Opening::Ellipse { a, b } if a == b);
    let sector_x = |r: usize| if r == 0 { 0.0 } else { z[2 * (r - 1)] };
    let sector_radius = |r: usize| if r == 0 { radius } else { z[2 * (r - 1) + 1] };
    let mut nodes = Vec::with_capacity(rows * n + 1);
    for r in 0..rows {
        let weight = if circular {
            0.0
        } else {
            (-sector_x(r) / radius).exp()
        };
        for c in 0..n {
            let u = codend.angle[r * n + c];
            let round = Vector3::new(0.0, (2.0 * PI * u).cos(), (2.0 * PI * u).sin());
            let shaped = codend.opening.point(u) / radius;
            nodes.push((shaped * weight + round * (1.0 - weight)) * sector_radius(r));
        }
    }
    nodes.push(Vector3::zeros());
    for (i, fixed) in codend.net.fixed.iter().enumerate().take(n) {
        if *fixed {
            nodes[i] = codend.net.nodes[i];
        }
    }
    // Axial positions row by row: the sector's spacing, shortened where a twine to the previous
    // row would be longer than the sector's twine of that row.
    // Twines by their far end (the generator orders every twine from row r to row r + 1).
    let mut incoming: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for (k, t) in codend.net.twines.iter().enumerate() {
        incoming[t.b].push(k);
    }
    let mut previous_x = 0.0;
    for r in 1..=rows {
        let sector_dx = if r < rows {
            sector_x(r)
        } else {
            z[z.len() - 1]
        } - sector_x(r - 1);
        let sector_lateral2 = if r < rows {
            let (ra, rb) = (sector_radius(r - 1), sector_radius(r));
            ra * ra + rb * rb - 2.0 * ra * rb * (PI / n as f64).cos()
        } else {
            sector_radius(r - 1).powi(2)
        };
        let longest2 = sector_dx * sector_dx + sector_lateral2;
        let mut dx = sector_dx;
        let range = if r < rows {
            r * n..(r + 1) * n
        } else {
            rows * n..rows * n + 1
        };
        for i in range.clone() {
            for t in incoming[i].iter().map(|&k| codend.net.twines[k]) {
                let (a, b) = (nodes[t.a], nodes[i]);
                let lateral2 = (b.y - a.y).powi(2) + (b.z - a.z).powi(2);
                dx = dx.min((longest2 - lateral2).max(0.0).sqrt());
            }
        }
        let x = previous_x + dx;
        for i in range {
            nodes[i].x = x;
        }
        previous_x = x;
    }
    nodes
}
