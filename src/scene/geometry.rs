//! The scene's net and how the opening inputs move it: a generated cod-end (its opening curve
//! takes the new size) or a net file (its fixed nodes are scaled in y and z by the ratio of
//! the new to the scene's opening size). Also the lift directions and the warm-start guess.

use super::config::{NetSource, SceneConfig};
use super::initial::initial_configuration;
use super::sector_guess::symmetric_configuration;
use super::SceneError;
use crate::model::{CatchRegion, LoadModel, TwineLaw};
use crate::net::{Codend, MeshType, Net, NetError, Opening};
use nalgebra::Vector3;
use std::path::Path;
use std::time::Instant;

/// The net of a scene with its opening bookkeeping.
pub(crate) enum NetGeometry {
    Codend {
        codend: Codend,
        radial: Vec<Vector3<f64>>,
        /// The knots' mesh-opening stiffness, N·m/rad (0: none).
        opening_stiffness: f64,
    },
    File {
        net: Net,
        /// Positions as read (the initial configuration at the reference opening).
        initial: Vec<Vector3<f64>>,
        radial: Vec<Vector3<f64>>,
        /// Opening size the file's fixed nodes correspond to, m.
        reference_size: (f64, f64),
        size: (f64, f64),
        codend_node: usize,
    },
}

/// The ratio of an elliptic opening's axes below which a cold solve under dead loads goes
/// through the circle first ([`NetGeometry::round_start_radius`]).
const FLAT_RATIO: f64 = 0.1;

impl NetGeometry {
    pub fn build(config: &SceneConfig, base: Option<&Path>) -> Result<Self, SceneError> {
        let file_net = match &config.net {
            NetSource::Codend(spec) => {
                let codend = Codend::with_mesh(*spec, config.mesh, config.opening)?;
                let radial = (0..codend.net.nodes.len())
                    .map(|i| codend.radial_direction(i))
                    .collect();
                return Ok(NetGeometry::Codend {
                    codend,
                    radial,
                    opening_stiffness: config.opening_stiffness,
                });
            }
            NetSource::File { file } => {
                let path = Path::new(file);
                let path = match base {
                    Some(b) if path.is_relative() => b.join(path),
                    _ => path.to_path_buf(),
                };
                Net::load(&path)?
            }
            NetSource::Inline(file) => file.clone().into_net()?,
        };
        config.opening.validate()?;
        if config.mesh != MeshType::Diamond || config.opening_stiffness != 0.0 {
            return Err(SceneError::Config(format!(
                "a net file has its own topology: the mesh type ({}) and the mesh-opening \
                 stiffness ({} N·m/rad, it needs the meshes' corners) are for generated nets",
                config.mesh.name(),
                config.opening_stiffness
            )));
        }
        let net = file_net;
        // Lift direction: radial direction of the node's initial position in the (y, z) plane.
        let radial = net
            .nodes
            .iter()
            .map(|p| {
                Vector3::new(0.0, p.y, p.z)
                    .try_normalize(1e-12)
                    .unwrap_or_else(Vector3::zeros)
            })
            .collect();
        let codend_node = (0..net.nodes.len())
            .filter(|&i| !net.fixed[i])
            .max_by(|&i, &j| net.nodes[i].x.total_cmp(&net.nodes[j].x))
            .expect("a valid net has a free node");
        let size = config.opening.size();
        Ok(NetGeometry::File {
            initial: net.nodes.clone(),
            net,
            radial,
            reference_size: size,
            size,
            codend_node,
        })
    }

    pub fn net(&self) -> &Net {
        match self {
            NetGeometry::Codend { codend, .. } => &codend.net,
            NetGeometry::File { net, .. } => net,
        }
    }

    pub fn codend(&self) -> Option<&Codend> {
        match self {
            NetGeometry::Codend { codend, .. } => Some(codend),
            NetGeometry::File { .. } => None,
        }
    }

    /// Unit lift direction per node (zero: no lift).
    pub fn radial(&self) -> &[Vector3<f64>] {
        match self {
            NetGeometry::Codend { radial, .. } | NetGeometry::File { radial, .. } => radial,
        }
    }

    /// The node reported as the cod-end.
    pub fn codend_node(&self) -> usize {
        match self {
            NetGeometry::Codend { codend, .. } => codend.codend_node,
            NetGeometry::File { codend_node, .. } => *codend_node,
        }
    }

    /// Current opening size (a, b), m.
    pub fn opening_size(&self) -> (f64, f64) {
        match self {
            NetGeometry::Codend { codend, .. } => codend.opening.size(),
            NetGeometry::File { size, .. } => *size,
        }
    }

    /// Moves the opening to size (a, b); unchanged on error (unreachable, bad size).
    pub fn set_opening_size(&mut self, a: f64, b: f64) -> Result<(), NetError> {
        match self {
            NetGeometry::Codend { codend, radial, .. } => {
                if codend.opening.size() == (a, b) {
                    return Ok(());
                }
                codend.set_opening(codend.opening.with_size(a, b))?;
                for (i, r) in radial.iter_mut().enumerate() {
                    *r = codend.radial_direction(i);
                }
                Ok(())
            }
            NetGeometry::File {
                net,
                initial,
                reference_size,
                size,
                ..
            } => {
                if !(a.is_finite() && a > 0.0 && b.is_finite() && b > 0.0) {
                    return Err(NetError::BadOpening(format!(
                        "sizes {a} m, {b} m must be finite and > 0"
                    )));
                }
                let (sa, sb) = (a / reference_size.0, b / reference_size.1);
                for (i, p) in net.nodes.iter_mut().enumerate() {
                    if net.fixed[i] {
                        let q = initial[i];
                        *p = Vector3::new(q.x, q.y * sa, q.z * sb);
                    }
                }
                *size = (a, b);
                Ok(())
            }
        }
    }

    /// First-order motion of every node's prescribed position (m per node; zero for free
    /// nodes) and of the lift directions (per node), when the opening size changes by
    /// `(da, db)` m.
    pub fn opening_motion(&self, da: f64, db: f64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        if da == 0.0 && db == 0.0 {
            // Both are linear in (da, db): exactly zero, without the trigonometry per node
            // (a derivative along the flow would spend a tenth of its time here).
            let zero = vec![Vector3::zeros(); self.net().nodes.len()];
            return (zero.clone(), zero);
        }
        match self {
            NetGeometry::Codend { codend, .. } => {
                let n = codend.net.nodes.len();
                (
                    (0..n).map(|i| codend.opening_motion(i, da, db)).collect(),
                    (0..n).map(|i| codend.radial_motion(i, da, db)).collect(),
                )
            }
            NetGeometry::File {
                net,
                initial,
                reference_size,
                ..
            } => {
                let motion = initial
                    .iter()
                    .zip(&net.fixed)
                    .map(|(q, &fixed)| {
                        if fixed {
                            Vector3::new(
                                0.0,
                                q.y * da / reference_size.0,
                                q.z * db / reference_size.1,
                            )
                        } else {
                            Vector3::zeros()
                        }
                    })
                    .collect();
                // A file net's lift directions come from its own initial positions.
                (motion, vec![Vector3::zeros(); net.nodes.len()])
            }
        }
    }

    /// The derivative of [`NetGeometry::warm_start`]'s rescaling at `positions` (m) per change
    /// `(da, db)` of the opening, for the free nodes (m per node; fixed nodes zero): y and z
    /// scaled by `da/a`, `db/b` with a weight fading from 1 at the opening to 0 at the far
    /// end. A smooth extension of the opening's motion into the net that keeps the twines'
    /// lengths to first order near the opening, where they are stiffest.
    pub fn opening_extension(
        &self,
        positions: &[Vector3<f64>],
        da: f64,
        db: f64,
    ) -> Vec<Vector3<f64>> {
        let (a, b) = self.opening_size();
        let length = positions.iter().map(|p| p.x).fold(0.0, f64::max);
        positions
            .iter()
            .zip(&self.net().fixed)
            .map(|(p, &fixed)| {
                if fixed {
                    return Vector3::zeros();
                }
                let w = if length > 0.0 {
                    (1.0 - p.x / length).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                Vector3::new(0.0, p.y * w * da / a, p.z * w * db / b)
            })
            .collect()
    }

    /// The initial configuration at the current opening: for a cod-end the mapped
    /// axisymmetric equilibrium under the flow loads and the catch pressure `catch` (region,
    /// Pa): the diamond net's own sector problem (`initial.rs`), the cyclic sector of the other
    /// families or with mesh-opening stiffness (`sector_guess.rs`); the cone if it is not found
    /// by the `deadline`; for a net file its own positions.
    pub fn initial_positions(
        &self,
        law: &TwineLaw,
        loads: &LoadModel,
        catch: Option<(&CatchRegion, f64)>,
        flow: Vector3<f64>,
        deadline: Option<Instant>,
    ) -> Vec<Vector3<f64>> {
        match self {
            NetGeometry::Codend {
                codend,
                opening_stiffness,
                ..
            } => {
                if codend.mesh == MeshType::Diamond && *opening_stiffness == 0.0 {
                    initial_configuration(codend, law, loads, catch, flow.norm(), deadline)
                } else {
                    symmetric_configuration(
                        codend,
                        law,
                        *opening_stiffness,
                        loads,
                        catch,
                        flow.norm(),
                        deadline,
                    )
                }
            }
            NetGeometry::File { net, .. } => net.nodes.clone(),
        }
    }

    /// The radius of the circle a cold solve goes through first (`cold.rs`), where that
    /// measured faster: a generated T90 or square net without knot bending on an elliptic
    /// opening that is not a circle. The cyclic sector's guess, blended from the circle onto
    /// the ellipse, is far from the equilibrium there (T90's short knot bars come out
    /// overstretched: 299 N of residual on a 20×10 net at 0.4 × 0.3 m), while the circle's
    /// guess is its equilibrium; the radius is √(ab), which measured best of √(ab), (a + b)/2
    /// and max(a, b). Without bending the energy is convex, so the route reaches the one
    /// equilibrium. `None` elsewhere: the diamond's own guess (rows shortened so that no twine
    /// is overstretched) measured no slower, and with knot bending (not convex) the route
    /// reached another, higher-energy equilibrium (20×10 diamond, k_b = 0.01 N·m/rad: 0.1 m
    /// away). Under dead loads a flat ellipse (b/a below [`FLAT_RATIO`]) takes the route too,
    /// whatever the mesh: on the paper net at 0.8 × 0.04 and 1.5 × 0.075 m the diamond's guess
    /// stopped at the cap (3.4e-3 and 2.6e-4 N after 200 iterations), the route converges in
    /// 92 and 206 (1.5 and 3.2 s); on the 20×10 net of 0.25 m meshes it is slower (145 → 191
    /// and 162 → 221 iterations, 0.03 → 0.06 s), and at b/a = 0.2 and 0.375 slower on both
    /// nets; under Morison drag it was no surer (paper net: both fail at 0.05, the route
    /// converged at 0.2 in 17.8 s; 20×10 at 0.05: 115 → 384 iterations), so not there. A
    /// flat four-knot opening likewise goes through the round one of half the sum of its
    /// semi-axes (the "circle" of a four-knot opening is the round one): at 0.8 × 0.04 m its own
    /// guess stopped at the cap (0.29 N on 20×10, 0.34 N on the paper net), the route
    /// converges in 251 and 584 iterations (0.08 and 7.4 s); every radius tried from 0.25 to
    /// 0.8 m converged on the paper net (417–592 iterations), √(ab) = 0.18 m did not.
    pub fn round_start_radius(&self, dead_loads: bool) -> Option<f64> {
        let NetGeometry::Codend {
            codend,
            opening_stiffness,
            ..
        } = self
        else {
            return None;
        };
        if *opening_stiffness != 0.0 {
            return None;
        }
        let flat = |a: f64, b: f64| dead_loads && a.min(b) < FLAT_RATIO * a.max(b);
        match codend.opening {
            Opening::Ellipse { a, b }
                if a != b && (codend.mesh != MeshType::Diamond || flat(a, b)) =>
            {
                Some((a * b).sqrt())
            }
            Opening::FourKnots { a, b } if flat(a, b) => Some(0.5 * (a + b)),
            _ => None,
        }
    }

    /// Warm-start guess after the opening moved from size `from` to the current one (see
    /// [`warm_start_guess`]).
    pub fn warm_start(
        &self,
        previous: &[Vector3<f64>],
        from: (f64, f64),
        out: &mut Vec<Vector3<f64>>,
    ) {
        warm_start_guess(self.net(), previous, from, self.opening_size(), out);
    }
}

/// Warm-start guess of `net` after its opening moved from size `from` to `to` (semi-axes, m):
/// the previous equilibrium `previous` with y and z scaled by a factor blending from the
/// opening's ratio at x = 0 to 1 at the far end; the fixed nodes exactly where `net` has them
/// (on the new opening). Written into `out`. What `Scene::update` starts from on the
/// minimisation path; public so that the benchmarks time the library's own guess.
pub fn warm_start_guess(
    net: &Net,
    previous: &[Vector3<f64>],
    from: (f64, f64),
    to: (f64, f64),
    out: &mut Vec<Vector3<f64>>,
) {
    out.clear();
    out.extend_from_slice(previous);
    if to != from {
        let (ra, rb) = (to.0 / from.0, to.1 / from.1);
        let length = previous.iter().map(|p| p.x).fold(0.0, f64::max);
        for (p, _) in out.iter_mut().zip(&net.fixed).filter(|(_, &f)| !f) {
            let w = if length > 0.0 {
                (1.0 - p.x / length).clamp(0.0, 1.0)
            } else {
                1.0
            };
            p.y *= 1.0 + (ra - 1.0) * w;
            p.z *= 1.0 + (rb - 1.0) * w;
        }
    }
    for (i, p) in out.iter_mut().enumerate() {
        if net.fixed[i] {
            *p = net.nodes[i];
        }
    }
}
