//! The physics of a net: the twine law, the total energy with its gradient and exact sparse
//! Hessian, the flow loads, and the outputs of an equilibrium. Depends on `net` only; knows no
//! solver.

mod axisymmetric;
mod energy;
mod law;
mod loads;
mod outputs;

pub use axisymmetric::AxisymmetricCodend;
pub use energy::{HessianPattern, SlackStiffness, TotalEnergy};
pub use law::{LawError, TwineLaw};
pub use loads::LoadModel;
pub use outputs::{NetForces, Summary};
