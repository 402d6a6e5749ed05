//! The interface of cosim's plant as an FMI 3.0 co-simulation FMU
//! (`cosim export-fmu`, the `cosim-fmu` library): its variables, their value
//! references, the model description and the instantiation token.
//!
//! Inputs are the torques `tau1` … `tauN` (N·m, held over each step), outputs
//! `q1` … `qN` (rad) and `qd1` … `qdN` (rad/s), named as the trace's
//! columns; their start values are the scenario's initial state. The FMU
//! steps the scenario's plant (robot, uncertainty, friction, disturbance,
//! drive, integrator and substep) exactly as a run does.

use crate::scenario::Loaded;

/// The file in the FMU's `resources/` that holds the resolved scenario.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// The file in the FMU's `resources/` that holds a URDF robot's description.
pub const URDF_FILE: &str = "robot.urdf";
/// The model identifier: the shared library is `binaries/<platform>/cosim_plant.so`.
pub const MODEL_IDENTIFIER: &str = "cosim_plant";
/// The FMI platform tuple of this build's shared library.
pub const PLATFORM: &str = "x86_64-linux";

/// One variable of the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variable {
    /// The independent variable `time` (s).
    Time,
    /// The torque input of joint `j` (0-based).
    Tau(usize),
    /// The position output of joint `j`.
    Q(usize),
    /// The velocity output of joint `j`.
    Qd(usize),
}

const TAU: u32 = 1;
const Q: u32 = 1001;
const QD: u32 = 2001;

impl Variable {
    /// Its value reference.
    pub fn reference(self) -> u32 {
        match self {
            Variable::Time => 0,
            Variable::Tau(j) => TAU + j as u32,
            Variable::Q(j) => Q + j as u32,
            Variable::Qd(j) => QD + j as u32,
        }
    }

    /// The variable of value reference `vr` in a robot of `dof` joints.
    pub fn of(vr: u32, dof: usize) -> Option<Variable> {
        let joint = |base: u32| (vr >= base && ((vr - base) as usize) < dof).then(|| (vr - base) as usize);
        match vr {
            0 => Some(Variable::Time),
            _ => joint(TAU).map(Variable::Tau).or_else(|| joint(Q).map(Variable::Q)).or_else(|| joint(QD).map(Variable::Qd)),
        }
    }
}

/// The instantiation token of an FMU whose resources hold `scenario_toml`:
/// its SHA-256, so an FMU whose model description and scenario disagree is
/// refused at instantiation.
pub fn instantiation_token(scenario_toml: &str) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(scenario_toml.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("{{cosim-{hex}}}")
}

/// `modelDescription.xml` of the plant of `loaded`, whose resources hold
/// `scenario_toml`; the initial state `(q0, qd0)` gives the outputs' start values.
pub fn model_description(loaded: &Loaded, scenario_toml: &str, q0: &[f64], qd0: &[f64]) -> String {
    let s = &loaded.scenario;
    let period = s.timing.period.0;
    let substep = s.timing.substep().0;
    let name = xml_escape(&s.run.name);
    let token = instantiation_token(scenario_toml);
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{name}\" instantiationToken=\"{token}\" \
         description=\"cosim's plant of scenario {name}: torques in, joint positions and velocities out\" \
         generationTool=\"cosim {}\" variableNamingConvention=\"flat\">\n",
        env!("CARGO_PKG_VERSION")
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" \
         fixedInternalStepSize=\"{}\" canGetAndSetFMUState=\"false\" canSerializeFMUState=\"false\" \
         providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\"/>\n",
        f(substep)
    ));
    x.push_str("  <UnitDefinitions>\n");
    for (unit, kg, m, s_, rad) in [("s", 0, 0, 1, 0), ("N.m", 1, 2, -2, 0), ("rad", 0, 0, 0, 1), ("rad/s", 0, 0, -1, 1)] {
        x.push_str(&format!("    <Unit name=\"{unit}\"><BaseUnit"));
        for (k, v) in [("kg", kg), ("m", m), ("s", s_), ("rad", rad)] {
            if v != 0 {
                x.push_str(&format!(" {k}=\"{v}\""));
            }
        }
        x.push_str("/></Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str(&format!("  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>\n", f(s.run.duration.0), f(period)));
    x.push_str("  <ModelVariables>\n");
    let var = |x: &mut String, v: Variable, name: &str, attrs: &str| {
        x.push_str(&format!("    <Float64 name=\"{name}\" valueReference=\"{}\" {attrs}/>\n", v.reference()));
    };
    var(&mut x, Variable::Time, "time", "causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"Simulation time\"");
    let dof = loaded.dof;
    for j in 0..dof {
        let d =
            format!("causality=\"input\" variability=\"continuous\" unit=\"N.m\" start=\"0\" description=\"torque of joint {}\"", j + 1);
        var(&mut x, Variable::Tau(j), &format!("tau{}", j + 1), &d);
    }
    let outputs: [Output; 2] = [(Variable::Q, "q", "rad", "position", q0), (Variable::Qd, "qd", "rad/s", "velocity", qd0)];
    for (variable, prefix, unit, what, start) in outputs {
        for j in 0..dof {
            let d = format!(
                "causality=\"output\" variability=\"continuous\" initial=\"exact\" unit=\"{unit}\" start=\"{}\" description=\"{what} of joint {}\"",
                f(start[j]),
                j + 1
            );
            var(&mut x, variable(j), &format!("{prefix}{}", j + 1), &d);
        }
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for (variable, ..) in outputs {
        for j in 0..dof {
            x.push_str(&format!("    <Output valueReference=\"{}\"/>\n", variable(j).reference()));
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// An output group: its variable, name prefix, unit, what it is, start values.
type Output<'a> = (fn(usize) -> Variable, &'a str, &'a str, &'a str, &'a [f64]);

/// `v` written so that it reads back as the same f64.
fn f(v: f64) -> String {
    format!("{v:?}")
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variable_is_found_by_its_reference_and_no_other_reference_names_one() {
        let dof = 3;
        let all: Vec<Variable> =
            std::iter::once(Variable::Time).chain((0..dof).flat_map(|j| [Variable::Tau(j), Variable::Q(j), Variable::Qd(j)])).collect();
        for v in &all {
            assert_eq!(Variable::of(v.reference(), dof), Some(*v));
        }
        let named = (0..3000).filter(|&vr| Variable::of(vr, dof).is_some()).count();
        assert_eq!(named, all.len());
    }
}
