//! The symmetry checks of the physics tests: every knot of each row of a circle's cod-end at
//! one radius, one x and its own angle, and the mirror image of a knot under z → −z or y → −y.

use codend::net::Codend;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Asserts every knot of each row at one radius and one x, within `tol` m.
pub fn check_rows_axisymmetric(codend: &Codend, positions: &[Vector3<f64>], tol: f64, what: &str) {
    let n = codend.spec.meshes_around;
    for r in 0..codend.spec.rows() {
        let row = &positions[r * n..(r + 1) * n];
        let radius = |p: &Vector3<f64>| p.y.hypot(p.z);
        let (rmin, rmax) = row
            .iter()
            .map(radius)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let (xmin, xmax) = row
            .iter()
            .map(|p| p.x)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        assert!(
            rmax - rmin <= tol,
            "{what}: row {r} radii spread {:e} m",
            rmax - rmin
        );
        assert!(
            xmax - xmin <= tol,
            "{what}: row {r} x spread {:e} m",
            xmax - xmin
        );
        // And each knot at its own angle 2πu(r, c).
        for c in 0..n {
            let p = row[c];
            let u = codend.angle[r * n + c];
            let expected = Vector3::new(
                p.x,
                radius(&p) * (2.0 * PI * u).cos(),
                radius(&p) * (2.0 * PI * u).sin(),
            );
            assert!(
                (p - expected).norm() <= tol,
                "{what}: knot ({r}, {c}) off its angle"
            );
        }
    }
    let cod = positions[codend.codend_node];
    assert!(
        cod.y.hypot(cod.z) <= tol,
        "{what}: cod-end off the axis: {cod:?}"
    );
}

/// Id of the mirror image of knot (r, c) under z → −z (u → −u), or y → −y (u → ½ − u).
pub fn mirror(codend: &Codend, i: usize, flip_y: bool) -> usize {
    if i == codend.codend_node {
        return i;
    }
    let n = codend.spec.meshes_around as i64;
    let (r, c) = ((i as i64) / n, (i as i64) % n);
    // u = (c − r/2)/N; −u ↔ c' = r − c; ½ − u ↔ c' = N/2 + r − c (N even).
    let c2 = if flip_y { n / 2 + r - c } else { r - c };
    (r * n + c2.rem_euclid(n)) as usize
}
