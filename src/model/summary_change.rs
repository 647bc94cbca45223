//! First-order change of an equilibrium's [`super::Summary`] along tangents of the equilibrium
//! path: what the sensitivities read off each tangent `dx` (`scene/sensitivity.rs`). What
//! depends on the equilibrium alone — which twine and knots are the maxima now, and the
//! gradient of the total energy with the loads held — is computed once
//! ([`SummaryBasis::at`]); each tangent is then a few dot products ([`SummaryBasis::change`]),
//! not a pass over the twines.

use super::bending::KnotBending;
use super::law::TwineLaw;
use crate::net::Net;
use nalgebra::Vector3;

/// First-order change of a [`super::Summary`] when the knots move by `dx` (m per node, fixed
/// ones included) and the loads change by `dloads` (N per node). Each maximum is
/// differentiated through the twine or knot that is the maximum now (a maximum is not
/// differentiable where two tie).
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryChange {
    /// Change of the largest stretch (of the twine that is the most stretched now).
    pub max_stretch: f64,
    /// Change of the largest tension (of the twine that is the most tensioned now), N.
    pub max_tension: f64,
    /// Change of the total energy, J.
    pub energy: f64,
    /// Change of the largest knot x (of the knot that is the furthest now), m.
    pub length: f64,
    /// Change of the largest distance from the axis (of the knot that is the furthest now), m.
    pub max_radius: f64,
}

/// A twine at the equilibrium: its ends, its direction and its rest length (m).
#[derive(Clone, Copy, Debug, PartialEq)]
struct TwineAt {
    ends: [usize; 2],
    direction: Vector3<f64>,
    rest_length: f64,
}

impl TwineAt {
    /// `d(L/l0)` when the knots move by `dx`.
    fn stretch_change(&self, dx: &[Vector3<f64>]) -> f64 {
        self.direction.dot(&(dx[self.ends[1]] - dx[self.ends[0]])) / self.rest_length
    }
}

/// What [`SummaryChange`] needs of one equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryBasis {
    /// The most stretched twine (the first of a tie).
    stretched: Option<TwineAt>,
    /// The most tensioned taut twine (the first of a tie) and its stiffness `W''(L/l0)`, N.
    tensioned: Option<(TwineAt, f64)>,
    /// The knot furthest along x, and the one furthest from the axis.
    furthest: usize,
    widest: usize,
    /// `∂E/∂x` per node with the loads held, N: the twines' and the knots' elastic gradient
    /// on every node (fixed ones too: they move along an opening change), minus the loads
    /// on the free ones.
    gradient: Vec<Vector3<f64>>,
}

impl SummaryBasis {
    /// The basis at `positions` (m) under `loads` (N per node), with the knots' mesh-opening
    /// stiffness `bending` if any. `None` for a net without knots.
    pub fn at(
        net: &Net,
        law: &TwineLaw,
        bending: Option<&KnotBending>,
        positions: &[Vector3<f64>],
        loads: &[Vector3<f64>],
    ) -> Option<Self> {
        let n = positions.len();
        let mut gradient = vec![Vector3::zeros(); n];
        let (mut stretched, mut tensioned) = (None, None);
        let (mut most_stretched, mut most_tensioned) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for t in &net.twines {
            let d = positions[t.b] - positions[t.a];
            let length = d.norm();
            let stretch = length / t.rest_length;
            let at = TwineAt {
                ends: [t.a, t.b],
                direction: d / length,
                rest_length: t.rest_length,
            };
            if stretch > most_stretched {
                most_stretched = stretch;
                stretched = Some(at);
            }
            if stretch <= 1.0 {
                continue;
            }
            let (tension, stiffness) = law.tension_stiffness(stretch);
            if tension > most_tensioned {
                most_tensioned = tension;
                tensioned = Some((at, stiffness));
            }
            // d(l0 W(t)) = T dL = T u·(dx_b − dx_a).
            let pull = at.direction * tension;
            gradient[t.b] += pull;
            gradient[t.a] -= pull;
        }
        if let Some(b) = bending {
            b.add_gradient(net, positions, &mut gradient);
        }
        for ((g, f), _) in gradient
            .iter_mut()
            .zip(loads)
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
        {
            *g -= f;
        }
        let furthest = (0..n).max_by(|&i, &j| positions[i].x.total_cmp(&positions[j].x))?;
        let radius = |p: &Vector3<f64>| p.y.hypot(p.z);
        let radii: Vec<f64> = positions.iter().map(radius).collect();
        let widest = (0..n).max_by(|&i, &j| radii[i].total_cmp(&radii[j]))?;
        Some(SummaryBasis {
            stretched,
            tensioned,
            furthest,
            widest,
            gradient,
        })
    }

    /// Bytes it holds (for the memory limit).
    pub fn bytes(&self) -> u64 {
        (self.gradient.len() * std::mem::size_of::<Vector3<f64>>()) as u64
    }

    /// The change along the tangent `dx` (m per node) at the equilibrium `positions` (m) of
    /// `net` the basis was computed at, with the loads' change `dloads` (N per node).
    pub fn change(
        &self,
        net: &Net,
        positions: &[Vector3<f64>],
        dx: &[Vector3<f64>],
        dloads: &[Vector3<f64>],
    ) -> SummaryChange {
        // dE = Σ T dL + dE_b − Σ_free (df·x + f·dx).
        let mut energy: f64 = self.gradient.iter().zip(dx).map(|(g, d)| g.dot(d)).sum();
        energy -= positions
            .iter()
            .zip(dloads)
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|((p, d), _)| d.dot(p))
            .sum::<f64>();
        let (p, r) = (
            positions[self.widest],
            positions[self.widest].y.hypot(positions[self.widest].z),
        );
        let max_radius = if r > 0.0 {
            (p.y * dx[self.widest].y + p.z * dx[self.widest].z) / r
        } else {
            0.0
        };
        SummaryChange {
            max_stretch: self.stretched.map_or(0.0, |t| t.stretch_change(dx)),
            max_tension: self
                .tensioned
                .map_or(0.0, |(t, stiffness)| stiffness * t.stretch_change(dx)),
            energy,
            length: dx[self.furthest].x,
            max_radius,
        }
    }
}
