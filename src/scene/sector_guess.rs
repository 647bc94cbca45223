//! Initial configuration of the cod-ends the diamond-only axisymmetric guess (`initial.rs`)
//! does not cover: T90 and square nets, and any net with mesh-opening stiffness. The one-sector
//! problem of the net's cyclic symmetry (`model::CyclicSector`) is solved by Newton for the
//! circle whose polygon through the row-0 angular positions has the opening's perimeter; loads
//! that follow the net (Morison drag, the catch pressure) are iterated on its own shape; the
//! sector is expanded onto the net and, where the opening is not a circle, each knot is blended
//! from the opening's shape (at x = 0) to the circle with weight `exp(−x / R)`, as `initial.rs`
//! does. Exact for a circle under axial flow; the paper's cone where the sector does not solve.

use super::initial::{initial_configuration, knot_loads};
use super::sector::{Sector, GUESS_TOLERANCE, SECTOR_TOLERANCE};
use crate::model::{CatchRegion, CyclicSector, LoadModel, SlackStiffness, TwineLaw};
use crate::net::{Codend, MeshType, Opening, CONE_STRETCH};
use crate::solver::{past, Newton, NewtonParams};
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::time::Instant;

/// Most fixed-point passes under loads that follow the net.
const FOLLOWER_PASSES: usize = 200;

/// Most Newton iterations of one sector solve. Where knot bars or hoops are slack at the
/// equilibrium (T90 near the cod-end node, square hoops) the last digits below
/// [`GUESS_TOLERANCE`] can take hundreds of iterations (a soft mode held by the slack-twine
/// regularisation); a guess that good is kept and the full solve polishes it if it must.
/// Under the mesh-opening stiffness the sector's energy is not convex and its shifted Newton
/// crawls: the 20×10 diamond net on the 0.4 m circle at 0.01 N·m/rad took 77 iterations with
/// faer's factorisation and 134 with codend's (the same factor to rounding), so 100 cut it off
/// short of a guess the full solve could finish (a sector iteration costs microseconds).
const SECTOR_ITERATIONS: usize = 300;

/// Unit radial direction at angular coordinate `u` (fraction of a turn).
fn round(u: f64) -> Vector3<f64> {
    Vector3::new(0.0, (2.0 * PI * u).cos(), (2.0 * PI * u).sin())
}

/// Radius of the circle whose polygon through the row-0 knots' angular positions has the
/// perimeter of the opening's (exact for a circle), m.
fn equivalent_radius(codend: &Codend) -> f64 {
    let points = codend.opening_positions();
    let k = points.len();
    let perimeter: f64 = (0..k)
        .map(|j| (points[(j + 1) % k] - points[j]).norm())
        .sum();
    let unit: f64 = (0..k)
        .map(|j| (round(codend.angle[(j + 1) % k]) - round(codend.angle[j])).norm())
        .sum();
    perimeter / unit
}

/// The initial configuration of `codend` under `law` with mesh-opening stiffness
/// `opening_stiffness` (N·m/rad), `loads` and the catch (region, Pa) at flow speed `speed` (m/s)
/// along the axis; the cone if the sector's first solve is not done by the `deadline`.
pub(crate) fn symmetric_configuration(
    codend: &Codend,
    law: &TwineLaw,
    opening_stiffness: f64,
    loads: &LoadModel,
    catch: Option<(&CatchRegion, f64)>,
    speed: f64,
    deadline: Option<Instant>,
) -> Vec<Vector3<f64>> {
    if !(speed > 0.0) {
        // No flow, no load: nothing to shape the net (as `initial.rs`).
        return codend.cone(CONE_STRETCH);
    }
    let radius = equivalent_radius(codend);
    let mut sector = CyclicSector::new(
        codend,
        radius,
        law.clone(),
        SlackStiffness::default(),
        opening_stiffness,
    );
    // The diamond net's radii start T90 and bent diamond nets well; not square nets, whose
    // hoops are slack at the equilibrium and whose strings hang longer than the diamond's
    // rows reach (100×104 square under Morison drag: from the diamond's radii the sector did
    // not converge in its 100 iterations, 37 N left for the full solve, which failed after
    // 305; from the shrunk cone it converges, 0 full iterations).
    let diamond = match codend.mesh {
        MeshType::Square => None,
        _ => diamond_start(codend, radius, law, loads, speed, deadline),
    };
    let start = diamond.unwrap_or_else(|| {
        let rows = codend.knot_rows() as f64;
        codend
            .cone(CONE_STRETCH)
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let shrink = 1.0 - codend.row(i) as f64 / rows;
                Vector3::new(p.x, 0.0, 0.0) + round(codend.angle[i]) * (radius * shrink)
            })
            .collect()
    });
    let mut z = sector.unknowns_of(&start, codend.codend_node);
    let Ok(mut newton) = Newton::new(&Sector(&sector)) else {
        return codend.cone(CONE_STRETCH);
    };
    let params = NewtonParams {
        tolerance: SECTOR_TOLERANCE,
        max_iterations: SECTOR_ITERATIONS,
        deadline,
        ..Default::default()
    };
    let radial: Vec<Vector3<f64>> = (0..codend.net.nodes.len())
        .map(|i| {
            if i == codend.codend_node {
                Vector3::zeros()
            } else {
                round(codend.angle[i])
            }
        })
        .collect();
    let flow = Vector3::new(speed, 0.0, 0.0);
    let mut per_node = vec![Vector3::zeros(); codend.net.nodes.len()];
    let passes = if loads.follows_the_net() || catch.is_some() {
        FOLLOWER_PASSES
    } else {
        1
    };
    let mut positions = start;
    let mut previous: Option<(Vec<Vector3<f64>>, f64)> = None;
    for pass in 0..passes {
        if past(deadline) {
            if pass == 0 {
                return codend.cone(CONE_STRETCH);
            }
            break;
        }
        if pass == 0 && loads.follows_the_net() {
            // The first pass under loads that follow the net: the per-knot estimate along the
            // flow, not the loads on the start shape, which is not the sector's own (on the
            // square net's start they left a sector that did not converge in 100 iterations;
            // from the estimate it converges and the passes below refine it).
            let (axial, _) = knot_loads(loads, speed, codend.spec.mesh_side);
            for (f, &fixed) in per_node.iter_mut().zip(&codend.net.fixed) {
                *f = if fixed {
                    Vector3::zeros()
                } else {
                    Vector3::new(axial, 0.0, 0.0)
                };
            }
        } else {
            loads.nodal_loads_at(&codend.net, &radial, &positions, flow, &mut per_node);
        }
        if let Some((region, pressure)) = catch {
            region.add_loads(&positions, pressure, &mut per_node);
        }
        sector.set_loads_from(codend, &per_node);
        if !sector.loads.iter().all(|f| f.iter().all(|v| v.is_finite())) {
            break;
        }
        let change = previous
            .as_ref()
            .map_or(f64::INFINITY, |(knots, codend_load)| {
                knots
                    .iter()
                    .zip(&sector.loads)
                    .map(|(a, b)| (a - b).norm())
                    .fold((codend_load - sector.codend_load).abs(), f64::max)
            });
        if change <= SECTOR_TOLERANCE {
            break;
        }
        previous = Some((sector.loads.clone(), sector.codend_load));
        let report = newton.minimise(&mut Sector(&sector), &mut z, &params, |_| {});
        if !report.residual.is_finite() {
            return codend.cone(CONE_STRETCH);
        }
        positions = sector.expand(codend, &z);
        if !(report.termination.converged() || report.residual <= GUESS_TOLERANCE) {
            // Short of its tolerance the sector's last point is still far better than the
            // cone (its energy is lower and it is symmetric): the full solve goes on from it.
            break;
        }
    }
    onto_the_opening(codend, positions, radius)
}

/// A start for the sector: the radii of the diamond net of the same size on the circle of
/// `radius` m, solved by its own axisymmetric problem (`initial.rs`: a millisecond), carried
/// over to the rows at the same fraction of the net's rows (interpolated); T90's knot bars
/// opened to their length at each row's radius; the rows as far apart along x as the longest
/// twine between them reaches slightly stretched (as the cone). None where the diamond net
/// cannot reach the circle.
fn diamond_start(
    codend: &Codend,
    radius: f64,
    law: &TwineLaw,
    loads: &LoadModel,
    speed: f64,
    deadline: Option<Instant>,
) -> Option<Vec<Vector3<f64>>> {
    let diamond = Codend::new(
        codend.spec,
        Opening::Ellipse {
            a: radius,
            b: radius,
        },
    )
    .ok()?;
    let solved = initial_configuration(&diamond, law, loads, None, speed, deadline);
    let rows = diamond.knot_rows();
    let mut radii: Vec<f64> = (0..rows)
        .map(|r| {
            let knots = diamond.row_knots(r);
            let count = knots.len() as f64;
            solved[knots].iter().map(|p| p.y.hypot(p.z)).sum::<f64>() / count
        })
        .collect();
    radii.push(0.0);
    let step = rows as f64 / codend.knot_rows() as f64;
    let row_radius = |r: usize| {
        let f = r as f64 * step;
        let (lo, w) = (f.floor() as usize, f.fract());
        radii[lo] + (radii[(lo + 1).min(rows)] - radii[lo]) * w
    };
    let mut nodes: Vec<Vector3<f64>> = (0..codend.net.nodes.len())
        .map(|i| {
            if i == codend.codend_node || codend.row(i) == 0 {
                return codend.net.nodes[i];
            }
            let rho = row_radius(codend.row(i));
            let mut u = codend.angle[i];
            if let MeshType::T90 { knot_side } = codend.mesh {
                // The bar's ends half its length either side of its centre.
                let (low, high) = if i % 2 == 0 { (i, i + 1) } else { (i - 1, i) };
                let centre = 0.5 * (codend.angle[low] + codend.angle[high]);
                let half = (0.5 * knot_side * CONE_STRETCH / rho).min(1.0).asin() / (2.0 * PI);
                u = if i == low {
                    centre - half
                } else {
                    centre + half
                };
            }
            round(u) * rho
        })
        .collect();
    for (i, p) in nodes.iter_mut().enumerate().take(codend.knots_per_row()) {
        *p = round(codend.angle[i]) * radius;
    }
    // Rows along x: each as far behind the previous as its longest twine from it allows.
    let mut dx = vec![0.0f64; codend.knot_rows() + 1];
    for t in &codend.net.twines {
        let (ra, rb) = (codend.row(t.a), codend.row(t.b));
        if rb == ra + 1 {
            let (a, b) = (nodes[t.a], nodes[t.b]);
            let lateral2 = (b.y - a.y).powi(2) + (b.z - a.z).powi(2);
            let reach2 = (CONE_STRETCH * t.rest_length).powi(2);
            dx[rb] = dx[rb].max((reach2 - lateral2).max(0.0).sqrt());
        }
    }
    let mut x = 0.0;
    for (i, p) in nodes.iter_mut().enumerate() {
        let r = codend.row(i);
        if r > 0 && codend.row_knots(r).start == i || i == codend.codend_node {
            x += dx[r];
        }
        p.x = x;
    }
    Some(nodes)
}

/// Blends the symmetric shape on the circle of `radius` onto the codend's opening: each knot
/// keeps its x and its distance from the axis, its direction going from the opening's shape at
/// x = 0 to the circle's with weight `exp(−x / R)`; the fixed knots exactly on the opening.
fn onto_the_opening(
    codend: &Codend,
    mut positions: Vec<Vector3<f64>>,
    radius: f64,
) -> Vec<Vector3<f64>> {
    let circular = matches!(codend.opening, Opening::Ellipse { a, b } if a == b);
    for (i, p) in positions.iter_mut().enumerate() {
        if codend.net.fixed[i] {
            *p = codend.net.nodes[i];
        } else if !circular && i != codend.codend_node {
            let u = codend.angle[i];
            let w = (-p.x / radius).exp();
            let direction = codend.opening.point(u) / radius * w + round(u) * (1.0 - w);
            *p = Vector3::new(p.x, 0.0, 0.0) + direction * p.y.hypot(p.z);
        }
    }
    positions
}
