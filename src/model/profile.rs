//! The shape of a generated cod-end row by row, what selectivity simulators take as input: per
//! knot row its mean x, its mean distance from the axis and the mean opening angle of its
//! meshes, and the same at a fixed number of stations along the net (the FMU's outputs).
//!
//! The opening angle of a row is the mean over its knots' opening corners (`net::Corner`
//! with an `OpeningMeasure`): diamond, the angle between a knot's two downstream twines and
//! between its two upstream twines (the top and bottom corners of its meshes: 0 closed along
//! the axis, 90° square-open; equivalently 180° minus the angle at the meshes' side knots); T90,
//! `2θ − π` with θ the angle between a bar end's knot bar and its downstream twine (twice that
//! twine's angle to the axis: 0 pulled closed, 90° unloaded); square, the angle between a
//! knot's around twine (towards +u) and its downstream twine (90° unless sheared).

use super::bending::CornerAngle;
use crate::net::{Codend, Corner, OpeningMeasure};
use nalgebra::Vector3;

/// The shape of one knot row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowShape {
    /// Mean x of the row's knots, m.
    pub x: f64,
    /// Mean distance of the row's knots from the x axis, m.
    pub radius: f64,
    /// Mean opening angle of the row's meshes, rad.
    pub opening_angle: f64,
}

/// The shape of knot row `r` of `codend` at `positions` (m).
pub fn row_shape(codend: &Codend, positions: &[Vector3<f64>], r: usize) -> RowShape {
    row_shape_of(codend, positions, None, r)
}

/// The first-order change of [`row_shape`] of row `r` when the knots at `positions` (m) move
/// by `dx` (m): mean dx, mean radial motion, mean change of the corners' opening angles (rad).
/// A knot on the axis or a straight corner (no direction to open in) adds no change: there the
/// mean is not differentiable.
pub fn row_shape_change(
    codend: &Codend,
    positions: &[Vector3<f64>],
    dx: &[Vector3<f64>],
    r: usize,
) -> RowShape {
    row_shape_of(codend, positions, Some(dx), r)
}

/// The row's shape at `positions`, or with `dx` its first-order change along `dx`.
fn row_shape_of(
    codend: &Codend,
    positions: &[Vector3<f64>],
    dx: Option<&[Vector3<f64>]>,
    r: usize,
) -> RowShape {
    let knots = codend.row_knots(r);
    let count = knots.len() as f64;
    let (mut x, mut radius) = (0.0, 0.0);
    for i in knots {
        let p = positions[i];
        match dx {
            None => {
                x += p.x;
                radius += p.y.hypot(p.z);
            }
            Some(dx) => {
                x += dx[i].x;
                let rho = p.y.hypot(p.z);
                if rho > 0.0 {
                    radius += (p.y * dx[i].y + p.z * dx[i].z) / rho;
                }
            }
        }
    }
    let corners = &codend.corners;
    let first = corners.partition_point(|c| codend.row(c.knot) < r);
    let (mut sum, mut measured) = (0.0, 0usize);
    for corner in corners[first..]
        .iter()
        .take_while(|c| codend.row(c.knot) == r)
    {
        if let Some(angle) = corner_opening(codend, positions, dx, corner) {
            sum += angle;
            measured += 1;
        }
    }
    RowShape {
        x: x / count,
        radius: radius / count,
        opening_angle: if measured > 0 {
            sum / measured as f64
        } else {
            0.0
        },
    }
}

/// The opening angle a mesh corner measures at `positions` (m), rad, or with `dx` its
/// first-order change along `dx` (0 where the corner is straight); None for a corner that
/// measures none.
fn corner_opening(
    codend: &Codend,
    positions: &[Vector3<f64>],
    dx: Option<&[Vector3<f64>]>,
    corner: &Corner,
) -> Option<f64> {
    let measure = corner.opening?;
    let far = |t: usize| {
        let twine = codend.net.twines[t];
        if twine.a == corner.knot {
            twine.b
        } else {
            twine.a
        }
    };
    let ends = [far(corner.twines[0]), far(corner.twines[1])];
    let arm = |end: usize| positions[end] - positions[corner.knot];
    let (theta, gradient) = CornerAngle::of(&arm(ends[0]), &arm(ends[1]));
    let value = match dx {
        None => theta,
        Some(dx) => gradient.map_or(0.0, |g| {
            let moved = |end: usize| dx[end] - dx[corner.knot];
            g.da.dot(&moved(ends[0])) + g.db.dot(&moved(ends[1]))
        }),
    };
    Some(match (measure, dx) {
        (OpeningMeasure::Angle, _) => value,
        (OpeningMeasure::FromKnotBar, None) => 2.0 * value - std::f64::consts::PI,
        (OpeningMeasure::FromKnotBar, Some(_)) => 2.0 * value,
    })
}

/// The mean opening angle of each knot's measuring corners at `positions` (m), rad, per node;
/// NaN for a node with none (the cod-end node).
pub fn knot_opening_angles(codend: &Codend, positions: &[Vector3<f64>]) -> Vec<f64> {
    let mut sum = vec![(0.0, 0usize); positions.len()];
    for corner in &codend.corners {
        if let Some(angle) = corner_opening(codend, positions, None, corner) {
            sum[corner.knot].0 += angle;
            sum[corner.knot].1 += 1;
        }
    }
    sum.iter()
        .map(|&(s, n)| if n > 0 { s / n as f64 } else { f64::NAN })
        .collect()
}

/// The shape of every knot row, from the opening (row 0) to the last row before the cod-end
/// node.
pub fn profile(codend: &Codend, positions: &[Vector3<f64>]) -> Vec<RowShape> {
    (0..codend.knot_rows())
        .map(|r| row_shape(codend, positions, r))
        .collect()
}

/// The first-order change of [`profile`] when the knots at `positions` (m) move by `dx` (m),
/// row by row ([`row_shape_change`]).
pub fn profile_change(
    codend: &Codend,
    positions: &[Vector3<f64>],
    dx: &[Vector3<f64>],
) -> Vec<RowShape> {
    (0..codend.knot_rows())
        .map(|r| row_shape_change(codend, positions, dx, r))
        .collect()
}

/// The knot rows of `stations` stations (≥ 1) spread evenly over `rows` rows: station
/// `s = 1 … S` at row `round((s − 1)(rows − 1)/(S − 1))`, the first at the opening and the last
/// at the last row (a single station is the opening).
pub fn station_rows(rows: usize, stations: usize) -> Vec<usize> {
    if stations <= 1 {
        return vec![0; stations];
    }
    (0..stations)
        .map(|s| ((s * (rows - 1)) as f64 / (stations - 1) as f64).round() as usize)
        .collect()
}
