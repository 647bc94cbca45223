//! The twines and chains the physics tests solve by hand: the laws they use, a straight chain
//! of twines with loads on its knots, the load each twine carries, and the check of every
//! twine's stretch against the law's.

use crate::common::{hand_stiffness, hand_tension, stretch_by_bisection};
use codend::model::TwineLaw;
use codend::net::{Net, Twine};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::Rng;

/// Laws of the single-twine and chain tests, N.
pub fn laws() -> Vec<Vec<f64>> {
    vec![
        vec![2777.0],
        TwineLaw::paper().k,
        vec![1000.0, 2.0e4, 3.0e5, 1.0e6],
    ]
}

/// A straight chain of `loads.len()` twines from a fixed node along `dir`, with rest lengths
/// from `rng`, each free node j (1-based) loaded by `loads[j−1] · dir`.
pub fn chain(dir: Vector3<f64>, loads: &[f64], rng: &mut SmallRng) -> Net {
    let k = loads.len();
    let rest: Vec<f64> = (0..k).map(|_| rng.gen_range(0.02..0.1)).collect();
    let mut nodes = vec![Vector3::new(0.1, -0.2, 0.3)];
    for l in &rest {
        let last = *nodes.last().unwrap();
        nodes.push(last + dir * (1.001 * l));
    }
    let twines = (0..k)
        .map(|i| Twine {
            a: i,
            b: i + 1,
            rest_length: rest[i],
        })
        .collect();
    let mut fixed = vec![false; k + 1];
    fixed[0] = true;
    let mut per_node = vec![Vector3::zeros()];
    per_node.extend(loads.iter().map(|f| dir * *f));
    Net::new(nodes, twines, fixed, Some(per_node)).expect("a chain")
}

/// Twine i carries the loads beyond it: S_i = Σ_{j > i} F_j, N.
fn carried(loads: &[f64]) -> Vec<f64> {
    (0..loads.len()).map(|i| loads[i..].iter().sum()).collect()
}

pub fn check_chain(
    net: &Net,
    positions: &[Vector3<f64>],
    k: &[f64],
    loads: &[f64],
    tol: f64,
    what: &str,
) {
    let carried = carried(loads);
    for (i, t) in net.twines.iter().enumerate() {
        let stretch = (positions[t.b] - positions[t.a]).norm() / t.rest_length;
        let expected = stretch_by_bisection(k, carried[i]);
        // Twine i's tension is off by at most the residuals of the nodes beyond it.
        let allowed = (loads.len() as f64) * tol / hand_stiffness(k, expected) + 8.0 * f64::EPSILON;
        assert!(
            (stretch - expected).abs() <= allowed,
            "{what}, twine {i}: stretch {stretch}, by hand {expected} for {} N (±{allowed:e})",
            carried[i]
        );
        assert!((hand_tension(k, expected) - carried[i]).abs() <= 1e-9 * carried[i]);
    }
}
