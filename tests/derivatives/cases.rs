//! The random nets of the derivative tests: a net as plain data (`CaseSpec`, so that proptest
//! can shrink it) and built with its evaluation point (`Case`); nets from a seeded generator
//! (random graphs with repeated twines, rest lengths making some twines slack and some taut,
//! random fixed sets, loads and laws) and the same as proptest strategies; and whether a net is
//! anchored (every free node joined through twines to a fixed one).

use codend::model::{SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Net, Twine};
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Twines shorter than this at the evaluation point are not generated, m (keeps u = d/L and
/// the sideways term T/L well conditioned for the differences).
const MIN_TWINE: f64 = 0.1;

/// A random net as plain data, so that proptest can shrink it.
#[derive(Clone, Debug)]
pub struct CaseSpec {
    /// Reference positions, m.
    pub reference: Vec<[f64; 3]>,
    /// Displacements of the evaluation point from the reference (used for free nodes), m.
    pub displacement: Vec<[f64; 3]>,
    pub fixed: Vec<bool>,
    /// (a, b, stretch at the evaluation point): the rest length is chosen to give that stretch.
    pub twines: Vec<(usize, usize, f64)>,
    pub law: TwineLaw,
    /// Dead load per node, N.
    pub loads: Vec<[f64; 3]>,
}

/// A random net built from a spec, with its evaluation point.
pub struct Case {
    pub net: Net,
    pub law: TwineLaw,
    /// Positions of all nodes at the evaluation point, m.
    pub at: Vec<Vector3<f64>>,
    /// Unknowns of the evaluation point (displacements of the free nodes from the reference).
    pub z: Vec<f64>,
    pub loads: Vec<Vector3<f64>>,
}

impl Case {
    pub fn energy(&self, slack: SlackStiffness, with_loads: bool) -> TotalEnergy {
        let mut e = TotalEnergy::new(&self.net, self.law.clone(), slack);
        if with_loads {
            e.set_loads(&self.loads);
        }
        e
    }

    pub fn free_nodes(&self) -> Vec<usize> {
        (0..self.net.nodes.len())
            .filter(|&i| !self.net.fixed[i])
            .collect()
    }

    pub fn stretch(&self, t: &Twine) -> f64 {
        (self.at[t.b] - self.at[t.a]).norm() / t.rest_length
    }
}

fn v3(p: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// Builds the net; None when no twine is long enough.
pub fn build(spec: CaseSpec) -> Option<Case> {
    let n = spec.reference.len();
    let mut fixed = spec.fixed.clone();
    if fixed.iter().all(|&f| f) {
        fixed[0] = false;
    }
    let at: Vec<Vector3<f64>> = (0..n)
        .map(|i| {
            let r = v3(&spec.reference[i]);
            if fixed[i] {
                r
            } else {
                r + v3(&spec.displacement[i])
            }
        })
        .collect();
    let mut twines = Vec::new();
    for &(a, b, stretch) in &spec.twines {
        let b = if a == b { (a + 1) % n } else { b };
        let length = (at[b] - at[a]).norm();
        if length < MIN_TWINE {
            continue;
        }
        twines.push(Twine {
            a,
            b,
            rest_length: length / stretch,
        });
    }
    if twines.is_empty() {
        return None;
    }
    let reference = spec.reference.iter().map(v3).collect();
    let net = Net::new(reference, twines, fixed.clone(), None).expect("valid random net");
    let mut z = Vec::new();
    for i in 0..n {
        if !fixed[i] {
            z.extend_from_slice(&spec.displacement[i]);
        }
    }
    Some(Case {
        net,
        law: spec.law,
        at,
        z,
        loads: spec.loads.iter().map(v3).collect(),
    })
}

/// A stretch at least 2 % from the kink: taut in [1.02, 1.3] or slack in [0.7, 0.98].
fn random_stretch(rng: &mut SmallRng) -> f64 {
    if rng.gen_bool(0.6) {
        rng.gen_range(1.02..1.3)
    } else {
        rng.gen_range(0.7..0.98)
    }
}

fn random_law(rng: &mut SmallRng) -> TwineLaw {
    match rng.gen_range(0..3) {
        0 => TwineLaw::linear(rng.gen_range(100.0..5000.0)),
        1 => TwineLaw::paper(),
        _ => TwineLaw {
            k: (0..4).map(|_| rng.gen_range(100.0..1e5)).collect(),
        },
    }
}

pub fn random_spec(rng: &mut SmallRng) -> CaseSpec {
    let n = rng.gen_range(2..=10);
    let mut point = |r: f64| [0, 1, 2].map(|_| rng.gen_range(-r..r));
    let reference = (0..n).map(|_| point(1.0)).collect();
    let displacement = (0..n).map(|_| point(0.05)).collect();
    let loads = (0..n).map(|_| point(1.0)).collect();
    let fixed = (0..n).map(|_| rng.gen_bool(0.3)).collect();
    let m = rng.gen_range(1..=2 * n);
    let twines = (0..m)
        .map(|_| {
            (
                rng.gen_range(0..n),
                rng.gen_range(0..n),
                random_stretch(rng),
            )
        })
        .collect();
    CaseSpec {
        reference,
        displacement,
        fixed,
        twines,
        law: random_law(rng),
        loads,
    }
}

/// Random nets from a seeded generator, with at least one slack and one taut twine over the set.
pub fn random_cases(seed: u64, count: usize) -> Vec<Case> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut cases = Vec::new();
    while cases.len() < count {
        if let Some(c) = build(random_spec(&mut rng)) {
            cases.push(c);
        }
    }
    let stretches: Vec<f64> = cases
        .iter()
        .flat_map(|c| {
            c.net
                .twines
                .iter()
                .map(|t| c.stretch(t))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(stretches.iter().any(|&t| t < 1.0) && stretches.iter().any(|&t| t > 1.0));
    cases
}

pub fn arb_point(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

fn arb_law() -> impl Strategy<Value = TwineLaw> {
    prop_oneof![
        (100.0..5000.0f64).prop_map(TwineLaw::linear),
        Just(TwineLaw::paper()),
        prop::collection::vec(100.0..1e5f64, 4).prop_map(|k| TwineLaw { k }),
    ]
}

fn arb_stretch() -> impl Strategy<Value = f64> {
    prop_oneof![1.02..1.3f64, 0.7..0.98f64]
}

pub fn arb_spec() -> impl Strategy<Value = CaseSpec> {
    (2usize..9).prop_flat_map(|n| {
        (
            prop::collection::vec(arb_point(1.0), n),
            prop::collection::vec(arb_point(0.05), n),
            prop::collection::vec(prop::bool::weighted(0.3), n),
            prop::collection::vec((0..n, 0..n, arb_stretch()), 1..2 * n),
            arb_law(),
            prop::collection::vec(arb_point(1.0), n),
        )
            .prop_map(
                |(reference, displacement, fixed, twines, law, loads)| CaseSpec {
                    reference,
                    displacement,
                    fixed,
                    twines,
                    law,
                    loads,
                },
            )
    })
}

pub fn arb_case() -> impl Strategy<Value = Case> {
    arb_spec().prop_filter_map("no twine long enough", build)
}

impl std::fmt::Debug for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Case")
            .field("net", &self.net)
            .field("law", &self.law)
            .field("at", &self.at)
            .finish()
    }
}

/// Whether every free node is joined through twines to a fixed node (then no rigid motion is
/// left and a Hessian with positive twine blocks is positive definite).
pub fn anchored(net: &Net) -> bool {
    let n = net.nodes.len();
    let mut reached: Vec<bool> = net.fixed.clone();
    loop {
        let mut changed = false;
        for t in &net.twines {
            if reached[t.a] != reached[t.b] {
                reached[t.a] = true;
                reached[t.b] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    (0..n).all(|i| reached[i])
}
