//! The checks of the model description against the FMI 2.0 rules the FMU relies on (version,
//! GUID placeholder, capability flags, unique names and value references, one type per
//! variable, causality, variability and initial, start values within bounds, units, the
//! ModelStructure's outputs and initial unknowns), and the checked variables they produce,
//! each with its Rust identifier, ready for `generate.rs`.

use crate::description::{ModelDescription, TypeAttributes, Unknowns};
use crate::{fail, GUID_PLACEHOLDER};
use std::collections::{BTreeSet, HashSet};

/// A checked variable, ready to be written as Rust.
pub struct Variable {
    pub name: String,
    pub ident: String,
    pub value_reference: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<String>,
    pub unit: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: String,
}

// The four enums below mirror those of `src/fmi/variables.rs` that the generated code names:
// each `variant` is the exact variant name written into `variables.rs`.

/// The FMI 2.0 base type: which of Real, Integer, Boolean, String the variable carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// The variant of the generated code's `Kind` (also the XML element's name).
    pub const fn variant(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

/// The causalities the FMU handles (FMI 2.0 also has `local` and `independent`; they fail).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
}

impl Causality {
    /// The causality with this XML spelling, if the FMU handles it.
    pub fn from_xml(xml: &str) -> Option<Causality> {
        match xml {
            "parameter" => Some(Causality::Parameter),
            "calculatedParameter" => Some(Causality::CalculatedParameter),
            "input" => Some(Causality::Input),
            "output" => Some(Causality::Output),
            _ => None,
        }
    }

    /// The variant of the generated code's `Causality`.
    pub const fn variant(self) -> &'static str {
        match self {
            Causality::Parameter => "Parameter",
            Causality::CalculatedParameter => "CalculatedParameter",
            Causality::Input => "Input",
            Causality::Output => "Output",
        }
    }
}

/// The FMI 2.0 variabilities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    /// The variability with this XML spelling, if it is FMI 2.0.
    pub fn from_xml(xml: &str) -> Option<Variability> {
        match xml {
            "constant" => Some(Variability::Constant),
            "fixed" => Some(Variability::Fixed),
            "tunable" => Some(Variability::Tunable),
            "discrete" => Some(Variability::Discrete),
            "continuous" => Some(Variability::Continuous),
            _ => None,
        }
    }

    /// The variant of the generated code's `Variability`.
    pub const fn variant(self) -> &'static str {
        match self {
            Variability::Constant => "Constant",
            Variability::Fixed => "Fixed",
            Variability::Tunable => "Tunable",
            Variability::Discrete => "Discrete",
            Variability::Continuous => "Continuous",
        }
    }
}

/// The FMI 2.0 values of the `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    /// The initial with this XML spelling, if it is FMI 2.0.
    pub fn from_xml(xml: &str) -> Option<Initial> {
        match xml {
            "exact" => Some(Initial::Exact),
            "approx" => Some(Initial::Approx),
            "calculated" => Some(Initial::Calculated),
            _ => None,
        }
    }

    /// The variant of the generated code's `Initial`.
    pub const fn variant(self) -> &'static str {
        match self {
            Initial::Exact => "Exact",
            Initial::Approx => "Approx",
            Initial::Calculated => "Calculated",
        }
    }
}

/// Checks the description against the FMI 2.0 rules the FMU relies on and converts the
/// variables.
pub fn check(md: &ModelDescription, text: &str) -> Vec<Variable> {
    if md.fmi_version != "2.0" {
        fail(&format!(
            "fmiVersion is {:?}, expected \"2.0\"",
            md.fmi_version
        ));
    }
    if md.guid != "@GUID@" || text.matches(GUID_PLACEHOLDER).count() != 1 {
        fail("the root element must carry guid=\"@GUID@\" exactly once (build.rs fills it in)");
    }
    let cs = &md.co_simulation;
    if cs.model_identifier.is_empty()
        || !cs
            .model_identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        fail("CoSimulation/@modelIdentifier must be a C identifier");
    }
    if cs.can_get_and_set_fmu_state != Some(true) || cs.can_serialize_fmu_state != Some(true) {
        fail(
            "the FMU implements FMU states: declare canGetAndSetFMUstate and canSerializeFMUstate",
        );
    }
    if cs.provides_directional_derivative != Some(true) {
        fail("the FMU implements fmi2GetDirectionalDerivative: declare providesDirectionalDerivative=\"true\"");
    }
    if cs.can_interpolate_inputs == Some(true) {
        fail("input interpolation is not implemented");
    }
    let units: HashSet<&str> = md
        .unit_definitions
        .iter()
        .flat_map(|u| u.units.iter().map(|u| u.name.as_str()))
        .collect();

    let mut names = HashSet::new();
    let mut idents = HashSet::new();
    let mut references = HashSet::new();
    let mut variables = Vec::new();
    for sv in &md.model_variables.variables {
        let name = &sv.name;
        let bad = |what: &str| -> ! { fail(&format!("variable {name}: {what}")) };
        if !names.insert(name.clone()) {
            bad("the name is not unique");
        }
        if !references.insert(sv.value_reference) {
            bad(&format!(
                "value reference {} is used twice (the FMU keeps them unique across types)",
                sv.value_reference
            ));
        }
        let ident = identifier(name);
        if !idents.insert(ident.clone()) {
            bad(&format!(
                "its Rust name {ident} collides with another variable's"
            ));
        }
        let typed: Vec<(Kind, &TypeAttributes)> = [
            (Kind::Real, &sv.real),
            (Kind::Integer, &sv.integer),
            (Kind::Boolean, &sv.boolean),
            (Kind::String, &sv.string),
        ]
        .into_iter()
        .filter_map(|(k, a)| a.as_ref().map(|a| (k, a)))
        .collect();
        let [(kind, attributes)] = typed[..] else {
            bad("needs exactly one of Real, Integer, Boolean, String");
        };
        let causality = sv.causality.as_deref().unwrap_or("local");
        let causality = Causality::from_xml(causality).unwrap_or_else(|| {
            bad(&format!(
                "causality {causality:?} is not handled by the FMU"
            ))
        });
        let variability = sv.variability.as_deref().unwrap_or("continuous");
        let variability = Variability::from_xml(variability)
            .unwrap_or_else(|| bad(&format!("variability {variability:?} is not FMI 2.0")));
        if variability == Variability::Continuous && kind != Kind::Real {
            bad("only Real variables may be continuous");
        }
        let initial = sv.initial.as_deref().map(|initial| {
            Initial::from_xml(initial)
                .unwrap_or_else(|| bad(&format!("initial {initial:?} is not FMI 2.0")))
        });
        match causality {
            Causality::Parameter => {
                if variability != Variability::Fixed
                    || initial != Some(Initial::Exact)
                    || attributes.start.is_none()
                {
                    bad("parameters are fixed, initial=\"exact\", with a start value");
                }
            }
            Causality::Input => {
                if initial.is_some() || attributes.start.is_none() {
                    bad("inputs carry a start value and no initial attribute");
                }
            }
            Causality::Output | Causality::CalculatedParameter => {
                if initial != Some(Initial::Calculated) || attributes.start.is_some() {
                    bad("outputs and calculated parameters are initial=\"calculated\" without start");
                }
                if causality == Causality::CalculatedParameter && variability != Variability::Fixed
                {
                    bad("calculated parameters are fixed");
                }
            }
        }
        if let Some(unit) = &attributes.unit {
            if kind != Kind::Real {
                bad("only Real variables have units");
            }
            if !units.contains(unit.as_str()) {
                bad(&format!("unit {unit:?} is not in UnitDefinitions"));
            }
        }
        if sv.description.trim().is_empty() {
            bad("every variable needs a description (it goes into the documentation)");
        }
        let number = |what: &str, s: &Option<String>| {
            s.as_ref().map(|s| {
                s.trim()
                    .parse::<f64>()
                    .unwrap_or_else(|_| bad(&format!("{what} {s:?} is not a number")))
            })
        };
        let min = number("min", &attributes.min);
        let max = number("max", &attributes.max);
        let start = attributes.start.as_ref().map(|s| match kind {
            Kind::Real => {
                let v: f64 = s
                    .trim()
                    .parse()
                    .unwrap_or_else(|_| bad(&format!("start {s:?} is not a Real")));
                if !v.is_finite() {
                    bad("start must be finite");
                }
                format!("Start::Real({v:?})")
            }
            Kind::Integer => {
                let v: i32 = s
                    .trim()
                    .parse()
                    .unwrap_or_else(|_| bad(&format!("start {s:?} is not an Integer")));
                format!("Start::Integer({v})")
            }
            Kind::Boolean => match s.trim() {
                "true" | "1" => "Start::Boolean(true)".to_string(),
                "false" | "0" => "Start::Boolean(false)".to_string(),
                _ => bad(&format!("start {s:?} is not a Boolean")),
            },
            Kind::String => format!("Start::String({s:?})"),
        });
        if let (Some(Ok(v)), Some(lo)) = (
            attributes.start.as_ref().map(|s| s.trim().parse::<f64>()),
            min,
        ) {
            if v < lo {
                bad("start is below min");
            }
        }
        if let (Some(Ok(v)), Some(hi)) = (
            attributes.start.as_ref().map(|s| s.trim().parse::<f64>()),
            max,
        ) {
            if v > hi {
                bad("start is above max");
            }
        }
        variables.push(Variable {
            name: name.clone(),
            ident,
            value_reference: sv.value_reference,
            kind,
            causality,
            variability,
            initial,
            start,
            unit: attributes.unit.clone(),
            min,
            max,
            description: sv.description.clone(),
        });
    }

    // ModelStructure: 1-based indices into ModelVariables.
    let indices = |u: &Option<Unknowns>| -> Vec<usize> {
        u.iter()
            .flat_map(|u| u.unknowns.iter().map(|u| u.index))
            .collect()
    };
    let listed_outputs = indices(&md.model_structure.outputs);
    let expected_outputs: Vec<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    if listed_outputs != expected_outputs {
        fail(&format!(
            "ModelStructure/Outputs lists {listed_outputs:?}; the outputs are at (1-based) {expected_outputs:?}"
        ));
    }
    // The outputs with a derivative (fmi2GetDirectionalDerivative) list their dependencies:
    // every one an input (the derivatives are with respect to the inputs).
    let inputs: BTreeSet<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(i, _)| i + 1)
        .collect();
    for u in md.model_structure.outputs.iter().flat_map(|u| &u.unknowns) {
        if let Some(deps) = &u.dependencies {
            for d in deps.split_whitespace() {
                let d: usize = d.parse().unwrap_or(0);
                if !inputs.contains(&d) {
                    fail(&format!(
                        "ModelStructure/Outputs: output {} depends on index {d}, which is not an input",
                        u.index
                    ));
                }
            }
        }
    }
    let listed_initial: BTreeSet<usize> = indices(&md.model_structure.initial_unknowns)
        .into_iter()
        .collect();
    let expected_initial: BTreeSet<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Calculated | Initial::Approx)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i + 1)
        .collect();
    if listed_initial != expected_initial {
        fail(&format!(
            "ModelStructure/InitialUnknowns lists {listed_initial:?}; expected {expected_initial:?}"
        ));
    }
    for category in md.log_categories.iter().flat_map(|c| &c.categories) {
        if category.name.is_empty() {
            fail("a log category has no name");
        }
    }
    variables
}

/// `net.meshesAround` → `NetMeshesAround`.
fn identifier(name: &str) -> String {
    let mut out = String::new();
    let mut upper = true;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            if upper {
                out.extend(c.to_uppercase());
            } else {
                out.push(c);
            }
            upper = false;
        } else {
            upper = true;
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'V');
    }
    out
}
