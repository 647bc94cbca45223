//! The physics of a net: the twine law, the total energy with its gradient and exact sparse
//! Hessian, the mesh-opening stiffness, the flow loads (dead, or following the net: Morison drag, the
//! catch pressure), and the outputs of an equilibrium. Depends on `net` only; knows no solver.

mod axisymmetric;
mod bending;
mod catch;
mod cyclic;
mod energy;
mod law;
mod loads;
mod morison;
mod outputs;
mod profile;
mod summary_change;

pub use axisymmetric::AxisymmetricCodend;
pub use bending::KnotBending;
pub use catch::CatchRegion;
pub use cyclic::CyclicSector;
pub use energy::{largest, HessianPattern, Parity, SlackStiffness, TotalEnergy};
pub use law::{LawError, TwineLaw};
pub use loads::LoadModel;
pub use outputs::{largest_residual_force, NetForces, Summary};
pub use profile::{
    knot_opening_angles, profile, profile_change, row_shape, row_shape_change, station_rows,
    RowShape,
};
pub use summary_change::{SummaryBasis, SummaryChange};
