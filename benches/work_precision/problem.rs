//! The quantities compared with the reference: what a user reads off an iterate (`Answer`),
//! its differences from the reference (`Errors`), and the cod-end under given inputs that every
//! run solves (`Problem`: the net with its fixed knots on the opening, the law and the loads).

use codend::model::{LoadModel, NetForces, SlackStiffness, TotalEnergy, TwineLaw};
use codend::net::{Codend, CodendSpec, Net};
use codend::scene::{NetSource, SceneConfig};
use nalgebra::Vector3;

/// What a user reads off an iterate.
#[derive(Clone, Copy, Debug)]
pub struct Answer {
    /// Cod-end node position, m.
    pub codend: Vector3<f64>,
    /// Force of the net on the opening, N.
    pub force: Vector3<f64>,
    pub max_stretch: f64,
    /// Largest nodal residual force, N.
    pub residual: f64,
}

/// Differences from the reference (Euclidean norms for vectors).
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    pub codend: f64,
    pub force: f64,
    pub max_stretch: f64,
    pub residual: f64,
}

impl Answer {
    pub fn errors(&self, reference: &Answer) -> Errors {
        Errors {
            codend: (self.codend - reference.codend).norm(),
            force: (self.force - reference.force).norm(),
            max_stretch: (self.max_stretch - reference.max_stretch).abs(),
            residual: self.residual,
        }
    }
}

/// A cod-end under given inputs: the net (fixed knots on the opening), law and loads.
pub struct Problem {
    pub net: Net,
    pub law: TwineLaw,
    pub load_model: LoadModel,
    pub radial: Vec<Vector3<f64>>,
    pub flow: Vector3<f64>,
    /// Opening size (a, b), m.
    pub size: (f64, f64),
    pub codend_node: usize,
    pub loads: Vec<Vector3<f64>>,
}

pub fn codend_spec(config: &SceneConfig) -> CodendSpec {
    match &config.net {
        NetSource::Codend(spec) => *spec,
        _ => panic!("the benchmark scenes are generated cod-ends"),
    }
}

impl Problem {
    pub fn new(config: &SceneConfig) -> Problem {
        let codend = Codend::new(codend_spec(config), config.opening).expect("valid cod-end");
        let radial: Vec<_> = (0..codend.net.nodes.len())
            .map(|i| codend.radial_direction(i))
            .collect();
        let flow = Vector3::from(config.flow);
        let mut loads = vec![Vector3::zeros(); radial.len()];
        config
            .loads
            .nodal_loads(&codend.net, &radial, flow, &mut loads);
        Problem {
            size: config.opening.size(),
            codend_node: codend.codend_node,
            net: codend.net,
            law: config.law.clone(),
            load_model: config.loads,
            radial,
            flow,
            loads,
        }
    }

    pub fn energy(&self) -> TotalEnergy {
        TotalEnergy::new(&self.net, self.law.clone(), SlackStiffness::default())
    }

    pub fn answer(&self, positions: &[Vector3<f64>], residual: f64) -> Answer {
        let forces = NetForces::compute(&self.net, &self.law, positions);
        Answer {
            codend: positions[self.codend_node],
            force: forces.opening_force,
            max_stretch: forces.max_stretch,
            residual,
        }
    }

    pub fn applied_load(&self) -> Vector3<f64> {
        self.loads
            .iter()
            .zip(&self.net.fixed)
            .filter(|(_, &f)| !f)
            .map(|(f, _)| f)
            .sum()
    }
}
