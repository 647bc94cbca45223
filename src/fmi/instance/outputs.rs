//! The outputs and calculated parameters, computed from the scene's equilibrium (the getters
//! that read them: `access.rs`).

use super::*;

impl Instance {
    /// The value of a checked variable (outputs need `prepare_get`).
    pub(super) fn read(&self, v: &Variable) -> Value {
        let index = match v.role {
            Role::Parameter(p) => p.index(),
            Role::Input(i) => i.index(),
            Role::Output(o) => return self.output(o),
            Role::Calculated(c) => return self.calculated(c),
        };
        self.values[index].clone()
    }

    pub(super) fn output(&self, output: Output) -> Value {
        let built = self.built.as_ref().expect("prepare_get checked");
        let o = built.scene.outputs();
        let r = &self.report;
        let count = |n: usize| Value::Integer(i32::try_from(n).unwrap_or(i32::MAX));
        match output {
            Output::CodendX => Value::Real(o.codend.x),
            Output::CodendY => Value::Real(o.codend.y),
            Output::CodendZ => Value::Real(o.codend.z),
            Output::DragX => Value::Real(o.opening_force.x),
            Output::DragY => Value::Real(o.opening_force.y),
            Output::DragZ => Value::Real(o.opening_force.z),
            Output::StretchMax => Value::Real(o.max_stretch),
            Output::TensionMax => Value::Real(o.max_tension),
            Output::SolverIterations => count(r.iterations),
            Output::SolverResidual => Value::Real(o.residual),
            Output::SolverConverged => Value::Boolean(r.converged),
            Output::NetLength => Value::Real(o.length),
            Output::NetMaxRadius => Value::Real(o.max_radius),
            Output::Energy => Value::Real(o.energy),
            Output::SolverSubsteps => count(r.substeps),
            Output::SolverSlackTwines => count(o.slack_twines),
            Output::SolverSolveTime => Value::Real(r.seconds),
            Output::CatchFrontRadius => Value::Real(o.catch_front_radius),
            Output::SolverLoadUpdates => count(r.load_updates),
            Output::CatchFrontOpeningAngle => Value::Real(built.scene.catch_front_opening_angle()),
            Output::ProfileX1
            | Output::ProfileX2
            | Output::ProfileX3
            | Output::ProfileX4
            | Output::ProfileX5
            | Output::ProfileX6
            | Output::ProfileX7
            | Output::ProfileX8
            | Output::ProfileX9
            | Output::ProfileX10
            | Output::ProfileRadius1
            | Output::ProfileRadius2
            | Output::ProfileRadius3
            | Output::ProfileRadius4
            | Output::ProfileRadius5
            | Output::ProfileRadius6
            | Output::ProfileRadius7
            | Output::ProfileRadius8
            | Output::ProfileRadius9
            | Output::ProfileRadius10
            | Output::ProfileOpeningAngle1
            | Output::ProfileOpeningAngle2
            | Output::ProfileOpeningAngle3
            | Output::ProfileOpeningAngle4
            | Output::ProfileOpeningAngle5
            | Output::ProfileOpeningAngle6
            | Output::ProfileOpeningAngle7
            | Output::ProfileOpeningAngle8
            | Output::ProfileOpeningAngle9
            | Output::ProfileOpeningAngle10 => self.profile_output(output),
        }
    }

    pub(super) fn calculated(&self, calculated: Calculated) -> Value {
        let net = self
            .built
            .as_ref()
            .expect("prepare_get checked")
            .scene
            .net();
        let count = |n: usize| Value::Integer(i32::try_from(n).unwrap_or(i32::MAX));
        match calculated {
            Calculated::NetNodes => count(net.nodes.len()),
            Calculated::NetTwines => count(net.twines.len()),
        }
    }
}
