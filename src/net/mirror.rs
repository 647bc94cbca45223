//! The mirror symmetries of a net in the planes z = 0 and y = 0: an involution σ of the nodes
//! that maps the net onto itself, twines onto twines of the same rest length and fixed nodes
//! onto fixed nodes, with the node positions of the layout mirrored (`(x, y, z) → (x, y, −z)`,
//! or `(x, −y, z)`). The diamond net with an even number of meshes around has both; the two
//! commute, and together they cut a symmetric scene to a quarter of its unknowns.
//!
//! Found from the net alone — positions matched to their mirror images, then the topology
//! checked — so a net of any family (or from a file) has one exactly when it is mirror
//! symmetric: nothing is assumed from the generator's conventions. Whether a *scene* keeps the
//! symmetry (its opening, flow and loads) is the scene's question (`scene/symmetry.rs`).

use super::Net;
use nalgebra::Vector3;

/// Relative distance (to the net's extent) within which a node counts as the mirror image of
/// another: the layout's positions come from trigonometric formulas, equal to rounding.
const MATCH: f64 = 1e-9;

/// The mirror map of a net's nodes in a coordinate plane through the axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    image: Vec<usize>,
    /// The coordinate the mirror reverses: 1 (the plane y = 0) or 2 (z = 0).
    axis: usize,
}

/// The mirror image of a vector in the plane z = 0.
#[inline]
pub fn reflect(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, v.y, -v.z)
}

/// The mirror image of a vector in the plane where coordinate `axis` is 0.
#[inline]
pub fn reflect_in(axis: usize, v: &Vector3<f64>) -> Vector3<f64> {
    let mut m = *v;
    m[axis] = -m[axis];
    m
}

impl Mirror {
    /// The mirror symmetry of `net` in the plane z = 0, if it has one.
    pub fn of(net: &Net) -> Option<Mirror> {
        Self::in_plane(net, 2)
    }

    /// The mirror symmetry of `net` in the plane where coordinate `axis` (1: y, 2: z) is 0,
    /// if it has one.
    pub fn in_plane(net: &Net, axis: usize) -> Option<Mirror> {
        assert!(
            axis == 1 || axis == 2,
            "a mirror plane through the axis: y or z"
        );
        let extent = net
            .nodes
            .iter()
            .flat_map(|p| p.iter().map(|c| c.abs()))
            .fold(0.0, f64::max);
        let cell = (MATCH * extent).max(f64::MIN_POSITIVE);
        let key = |p: &Vector3<f64>| p.map(|c| (c / cell).round() as i64);
        // Nodes sorted by their cell: a mirror image is found by binary search.
        let mut cells: Vec<([i64; 3], usize)> = net
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let k = key(p);
                ([k.x, k.y, k.z], i)
            })
            .collect();
        cells.sort_unstable();
        if cells.windows(2).any(|w| w[0].0 == w[1].0) {
            return None; // two nodes in one cell: no unique matching
        }
        let lookup = |k: [i64; 3]| {
            cells
                .binary_search_by(|(c, _)| c.cmp(&k))
                .ok()
                .map(|at| cells[at].1)
        };
        let mut image = Vec::with_capacity(net.nodes.len());
        for p in &net.nodes {
            let m = reflect_in(axis, p);
            let k = key(&m);
            let close = |j: &usize| (net.nodes[*j] - m).norm() <= 2.0 * cell;
            // Its own cell first; a rounding-sized difference may fall across a cell boundary.
            let found = lookup([k.x, k.y, k.z]).filter(close).or_else(|| {
                (-1..=1)
                    .flat_map(|dx| {
                        (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| (dx, dy, dz)))
                    })
                    .filter_map(|(dx, dy, dz)| lookup([k.x + dx, k.y + dy, k.z + dz]))
                    .find(close)
            })?;
            image.push(found);
        }
        let mirror = Mirror { image, axis };
        mirror.maps_onto_itself(net).then_some(mirror)
    }

    /// Whether σ is an involution that keeps the fixed nodes and the twines with their rest
    /// lengths (the elastic energy is then invariant under the mirror).
    fn maps_onto_itself(&self, net: &Net) -> bool {
        let involution = self
            .image
            .iter()
            .enumerate()
            .all(|(i, &j)| self.image[j] == i);
        let fixed = (0..net.nodes.len()).all(|i| net.fixed[i] == net.fixed[self.image[i]]);
        if !(involution && fixed) {
            return false;
        }
        let pair = |a: usize, b: usize| (a.min(b), a.max(b));
        let mut twines: Vec<((usize, usize), f64)> = net
            .twines
            .iter()
            .map(|t| (pair(t.a, t.b), t.rest_length))
            .collect();
        twines.sort_unstable_by_key(|t| t.0);
        net.twines.iter().all(|t| {
            let mirrored = pair(self.image[t.a], self.image[t.b]);
            twines
                .binary_search_by_key(&mirrored, |t| t.0)
                .is_ok_and(|at| twines[at].1 == t.rest_length)
        })
    }

    /// The mirror image σ(i) of node `i`.
    pub fn image(&self, i: usize) -> usize {
        self.image[i]
    }

    /// The coordinate the mirror reverses: 1 (y) or 2 (z).
    pub fn axis(&self) -> usize {
        self.axis
    }

    /// The mirror image of the vector `v`.
    #[inline]
    pub fn reflect(&self, v: &Vector3<f64>) -> Vector3<f64> {
        reflect_in(self.axis, v)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.image.len()
    }

    /// Whether the map is empty (a net has at least one node: never).
    pub fn is_empty(&self) -> bool {
        self.image.is_empty()
    }

    /// Largest distance of a node of `positions` from the mirror image of its image, m (0 for
    /// exactly symmetric positions).
    pub fn asymmetry(&self, positions: &[Vector3<f64>]) -> f64 {
        positions
            .iter()
            .enumerate()
            .map(|(i, p)| (p - self.reflect(&positions[self.image[i]])).norm())
            .fold(0.0, f64::max)
    }

    /// Makes `positions` exactly symmetric: each node pair set to the mean of one and the
    /// mirror image of the other, nodes on the plane put on it.
    pub fn symmetrise(&self, positions: &mut [Vector3<f64>]) {
        self.symmetrise_where(positions, |_| true);
    }

    /// As [`Mirror::symmetrise`], for the nodes where `which` holds only (it must hold for
    /// both nodes of a pair or neither: e.g. the free nodes, as σ keeps the fixed ones).
    pub fn symmetrise_where(&self, positions: &mut [Vector3<f64>], which: impl Fn(usize) -> bool) {
        for i in 0..positions.len() {
            let j = self.image[i];
            if j < i || !which(i) {
                continue;
            }
            let mean = 0.5 * (positions[i] + self.reflect(&positions[j]));
            positions[i] = mean;
            positions[j] = self.reflect(&mean);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{Codend, CodendSpec, MeshType, Opening, Twine};

    fn codend(mesh: MeshType, around: usize) -> Net {
        let spec = CodendSpec {
            meshes_around: around,
            meshes_along: 6,
            mesh_side: 0.1,
        };
        Codend::with_mesh(spec, mesh, Opening::Ellipse { a: 0.25, b: 0.2 })
            .expect("valid cod-end")
            .net
    }

    #[test]
    fn every_mesh_family_on_an_ellipse_is_mirror_symmetric_in_z() {
        for mesh in [
            MeshType::Diamond,
            MeshType::T90 { knot_side: 0.02 },
            MeshType::Square,
        ] {
            for around in [20, 21] {
                let net = codend(mesh, around);
                let mirror = Mirror::of(&net).unwrap_or_else(|| panic!("{mesh:?} {around}"));
                assert_eq!(mirror.len(), net.nodes.len());
                // The layout itself is symmetric to rounding (trigonometric positions).
                assert!(mirror.asymmetry(&net.nodes) < 1e-12, "{mesh:?} {around}");
            }
        }
    }

    #[test]
    fn the_diamond_net_with_an_even_number_around_is_mirror_symmetric_in_y_too() {
        let net = codend(MeshType::Diamond, 20);
        let (y, z) = (
            Mirror::in_plane(&net, 1).unwrap(),
            Mirror::of(&net).unwrap(),
        );
        assert_eq!((y.axis(), z.axis()), (1, 2));
        assert!(y.asymmetry(&net.nodes) < 1e-12);
        // The two mirrors commute: together they are a group of four maps.
        assert!((0..net.nodes.len()).all(|i| y.image(z.image(i)) == z.image(y.image(i))));
        assert!((0..net.nodes.len()).any(|i| y.image(i) != z.image(i)));
        // An odd number around puts no knot of a row at the mirror image in y of another.
        assert!(Mirror::in_plane(&codend(MeshType::Diamond, 21), 1).is_none());
    }

    #[test]
    fn a_net_broken_by_one_rest_length_or_one_position_has_no_mirror() {
        let net = codend(MeshType::Diamond, 20);
        let mut longer = net.clone();
        longer.twines[7].rest_length *= 1.01;
        assert!(Mirror::of(&longer).is_none());
        let mut moved = net.clone();
        let free = (0..moved.nodes.len()).find(|&i| !moved.fixed[i]).unwrap();
        moved.nodes[free].z += 1e-3;
        assert!(Mirror::of(&moved).is_none());
        let mut extra = net;
        let (a, b) = (extra.twines[0].a, extra.twines[3].b);
        extra.twines.push(Twine {
            a,
            b,
            rest_length: 0.1,
        });
        // Only when the new twine happens to be its own mirror image does the map survive.
        if let Some(m) = Mirror::of(&extra) {
            assert!((m.image(a) == a && m.image(b) == b) || (m.image(a) == b && m.image(b) == a));
        }
    }

    #[test]
    fn symmetrise_makes_positions_exactly_symmetric() {
        let net = codend(MeshType::T90 { knot_side: 0.02 }, 20);
        let mirror = Mirror::of(&net).unwrap();
        let mut p = net.nodes.clone();
        for (i, q) in p.iter_mut().enumerate() {
            q.z += 1e-6 * (i as f64).sin();
        }
        assert!(mirror.asymmetry(&p) > 1e-7);
        mirror.symmetrise(&mut p);
        assert_eq!(mirror.asymmetry(&p), 0.0);
    }
}
