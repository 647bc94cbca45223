//! The checks of the model description against the FMI 2.0 rules the FMU relies on (version,
//! GUID placeholder, capability flags, unique names and value references, one type per
//! variable, causality, variability and initial, start values within bounds, units, the
//! ModelStructure's outputs and initial unknowns), and the checked variables they produce,
//! each with its Rust identifier and its kind, causality, variability and initial as enums,
//! ready for `generate.rs`.

use crate::description::{
    CoSimulation, ModelDescription, ScalarVariable, TypeAttributes, Unknowns,
};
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

// A variable's kind, causality, variability and initial: the FMU's own enums, from the one
// file both compile (the build script uses only part of it).
#[allow(dead_code)]
#[path = "../src/fmi/attributes.rs"]
mod attributes;
pub use attributes::{Causality, Initial, Kind, Variability};

/// Checks the description against the FMI 2.0 rules the FMU relies on and converts the
/// variables: returns them in XML order, or fails the build (through `fail`, with a message
/// naming what is wrong) at the first violation. The checks run in this order: the root
/// element, the capability flags, each variable in XML order (all of one variable's checks
/// before the next variable's), the ModelStructure's outputs, its initial unknowns, and the
/// log categories.
pub fn check(md: &ModelDescription, text: &str) -> Vec<Variable> {
    check_root(md, text);
    check_capabilities(&md.co_simulation);
    let units = unit_names(md);
    let variables = check_variables(md, &units);
    check_outputs(md, &variables);
    check_initial_unknowns(md, &variables);
    check_log_categories(md);
    variables
}

/// The root element: fmiVersion is 2.0 and the GUID is the placeholder, once in the text.
fn check_root(md: &ModelDescription, text: &str) {
    if md.fmi_version != "2.0" {
        fail(&format!(
            "fmiVersion is {:?}, expected \"2.0\"",
            md.fmi_version
        ));
    }
    if md.guid != "@GUID@" || text.matches(GUID_PLACEHOLDER).count() != 1 {
        fail("the root element must carry guid=\"@GUID@\" exactly once (build.rs fills it in)");
    }
}

/// CoSimulation: the model identifier is a C identifier, and the flags declare what the FMU
/// implements (FMU states, directional derivatives) and not what it lacks (interpolation).
fn check_capabilities(cs: &CoSimulation) {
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
}

/// The names of the units UnitDefinitions declares (none without UnitDefinitions).
fn unit_names(md: &ModelDescription) -> HashSet<&str> {
    md.unit_definitions
        .iter()
        .flat_map(|u| u.units.iter().map(|u| u.name.as_str()))
        .collect()
}

/// Every ScalarVariable, in XML order, each checked whole before the next; `units` are the
/// declared unit names.
fn check_variables(md: &ModelDescription, units: &HashSet<&str>) -> Vec<Variable> {
    let mut seen = Seen::default();
    let mut variables = Vec::new();
    for sv in &md.model_variables.variables {
        variables.push(check_variable(sv, units, &mut seen));
    }
    variables
}

/// The variable a failure names: every per-variable message reads `variable <name>: <what>`.
struct Culprit<'a>(&'a str);

impl Culprit<'_> {
    /// Fails the build with `what` about this variable.
    fn fail(&self, what: &str) -> ! {
        fail(&format!("variable {}: {what}", self.0))
    }
}

/// One ScalarVariable, checked in this order: its name, value reference and Rust name are
/// unique (`seen` takes them); one type; causality, variability and initial; the unit; a
/// description; the start value and bounds.
fn check_variable(sv: &ScalarVariable, units: &HashSet<&str>, seen: &mut Seen) -> Variable {
    let at = Culprit(&sv.name);
    let ident = seen.admit(sv, &at);
    let (kind, attributes) = type_of(sv, &at);
    let (causality, variability, initial) =
        causality_variability_initial(sv, kind, attributes, &at);
    check_unit(kind, attributes, units, &at);
    if sv.description.trim().is_empty() {
        at.fail("every variable needs a description (it goes into the documentation)");
    }
    let (start, min, max) = start_and_bounds(kind, attributes, &at);
    Variable {
        name: sv.name.clone(),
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
    }
}

/// What the variables checked so far have taken: names, value references (unique across
/// types) and Rust names.
#[derive(Default)]
struct Seen {
    names: HashSet<String>,
    references: HashSet<u32>,
    idents: HashSet<String>,
}

impl Seen {
    /// Takes the variable's name, value reference and Rust name, failing at the first one
    /// already taken (in that order); returns the Rust name.
    fn admit(&mut self, sv: &ScalarVariable, at: &Culprit) -> String {
        if !self.names.insert(sv.name.clone()) {
            at.fail("the name is not unique");
        }
        if !self.references.insert(sv.value_reference) {
            at.fail(&format!(
                "value reference {} is used twice (the FMU keeps them unique across types)",
                sv.value_reference
            ));
        }
        let ident = identifier(&sv.name);
        if !self.idents.insert(ident.clone()) {
            at.fail(&format!(
                "its Rust name {ident} collides with another variable's"
            ));
        }
        ident
    }
}

/// The variable's type and its attributes: it carries exactly one of Real, Integer, Boolean,
/// String.
fn type_of<'a>(sv: &'a ScalarVariable, at: &Culprit) -> (Kind, &'a TypeAttributes) {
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
        at.fail("needs exactly one of Real, Integer, Boolean, String");
    };
    (kind, attributes)
}

/// Causality (default `local`, which the FMU does not handle), variability (default
/// `continuous`, for Real variables only) and initial, and the combinations the FMU relies on:
/// parameters fixed and exact with a start, inputs with a start and no initial, outputs and
/// calculated parameters calculated without a start (calculated parameters fixed).
fn causality_variability_initial(
    sv: &ScalarVariable,
    kind: Kind,
    attributes: &TypeAttributes,
    at: &Culprit,
) -> (Causality, Variability, Option<Initial>) {
    let causality = sv.causality.as_deref().unwrap_or("local");
    let causality = Causality::from_xml(causality).unwrap_or_else(|| {
        at.fail(&format!(
            "causality {causality:?} is not handled by the FMU"
        ))
    });
    let variability = sv.variability.as_deref().unwrap_or("continuous");
    let variability = Variability::from_xml(variability)
        .unwrap_or_else(|| at.fail(&format!("variability {variability:?} is not FMI 2.0")));
    if variability == Variability::Continuous && kind != Kind::Real {
        at.fail("only Real variables may be continuous");
    }
    let initial = sv.initial.as_deref().map(|initial| {
        Initial::from_xml(initial)
            .unwrap_or_else(|| at.fail(&format!("initial {initial:?} is not FMI 2.0")))
    });
    match causality {
        Causality::Parameter => {
            if variability != Variability::Fixed
                || initial != Some(Initial::Exact)
                || attributes.start.is_none()
            {
                at.fail("parameters are fixed, initial=\"exact\", with a start value");
            }
        }
        Causality::Input => {
            if initial.is_some() || attributes.start.is_none() {
                at.fail("inputs carry a start value and no initial attribute");
            }
        }
        Causality::Output | Causality::CalculatedParameter => {
            if initial != Some(Initial::Calculated) || attributes.start.is_some() {
                at.fail(
                    "outputs and calculated parameters are initial=\"calculated\" without start",
                );
            }
            if causality == Causality::CalculatedParameter && variability != Variability::Fixed {
                at.fail("calculated parameters are fixed");
            }
        }
    }
    (causality, variability, initial)
}

/// The unit, if any: only Real variables have one, and it is declared in UnitDefinitions
/// (`units`).
fn check_unit(kind: Kind, attributes: &TypeAttributes, units: &HashSet<&str>, at: &Culprit) {
    if let Some(unit) = &attributes.unit {
        if kind != Kind::Real {
            at.fail("only Real variables have units");
        }
        if !units.contains(unit.as_str()) {
            at.fail(&format!("unit {unit:?} is not in UnitDefinitions"));
        }
    }
}

/// The start value as the generated code's `Start` literal, and min and max as numbers, in
/// that tuple order; checked in the order min, max, start, then the start (if it reads as a
/// number) within [min, max].
fn start_and_bounds(
    kind: Kind,
    attributes: &TypeAttributes,
    at: &Culprit,
) -> (Option<String>, Option<f64>, Option<f64>) {
    let number = |what: &str, s: &Option<String>| {
        s.as_ref().map(|s| {
            s.trim()
                .parse::<f64>()
                .unwrap_or_else(|_| at.fail(&format!("{what} {s:?} is not a number")))
        })
    };
    let min = number("min", &attributes.min);
    let max = number("max", &attributes.max);
    let start = attributes
        .start
        .as_ref()
        .map(|s| start_literal(kind, s, at));
    if let (Some(Ok(v)), Some(lo)) = (
        attributes.start.as_ref().map(|s| s.trim().parse::<f64>()),
        min,
    ) {
        if v < lo {
            at.fail("start is below min");
        }
    }
    if let (Some(Ok(v)), Some(hi)) = (
        attributes.start.as_ref().map(|s| s.trim().parse::<f64>()),
        max,
    ) {
        if v > hi {
            at.fail("start is above max");
        }
    }
    (start, min, max)
}

/// The generated code's `Start` literal for the start value `s` of a variable of this type,
/// failing if `s` is not a value of the type (a Real must also be finite).
fn start_literal(kind: Kind, s: &str, at: &Culprit) -> String {
    match kind {
        Kind::Real => {
            let v: f64 = s
                .trim()
                .parse()
                .unwrap_or_else(|_| at.fail(&format!("start {s:?} is not a Real")));
            if !v.is_finite() {
                at.fail("start must be finite");
            }
            format!("Start::Real({v:?})")
        }
        Kind::Integer => {
            let v: i32 = s
                .trim()
                .parse()
                .unwrap_or_else(|_| at.fail(&format!("start {s:?} is not an Integer")));
            format!("Start::Integer({v})")
        }
        Kind::Boolean => match s.trim() {
            "true" | "1" => "Start::Boolean(true)".to_string(),
            "false" | "0" => "Start::Boolean(false)".to_string(),
            _ => at.fail(&format!("start {s:?} is not a Boolean")),
        },
        Kind::String => format!("Start::String({s:?})"),
    }
}

/// The 1-based indices into ModelVariables that an Outputs or InitialUnknowns element lists,
/// in its order (none without the element).
fn indices(u: &Option<Unknowns>) -> Vec<usize> {
    u.iter()
        .flat_map(|u| u.unknowns.iter().map(|u| u.index))
        .collect()
}

/// The 1-based indices of the variables for which `which` holds, in XML order.
fn positions(variables: &[Variable], which: impl Fn(&Variable) -> bool) -> Vec<usize> {
    variables
        .iter()
        .enumerate()
        .filter(|(_, v)| which(v))
        .map(|(i, _)| i + 1)
        .collect()
}

/// ModelStructure/Outputs: lists exactly the outputs, in XML order, and each output's
/// dependencies, if listed, are inputs.
fn check_outputs(md: &ModelDescription, variables: &[Variable]) {
    let listed_outputs = indices(&md.model_structure.outputs);
    let expected_outputs = positions(variables, |v| v.causality == Causality::Output);
    if listed_outputs != expected_outputs {
        fail(&format!(
            "ModelStructure/Outputs lists {listed_outputs:?}; the outputs are at (1-based) {expected_outputs:?}"
        ));
    }
    // The outputs with a derivative (fmi2GetDirectionalDerivative) list their dependencies:
    // every one an input (the derivatives are with respect to the inputs).
    let inputs: BTreeSet<usize> = positions(variables, |v| v.causality == Causality::Input)
        .into_iter()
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
}

/// ModelStructure/InitialUnknowns: lists (as a set) exactly the outputs with initial
/// calculated or approx and the calculated parameters.
fn check_initial_unknowns(md: &ModelDescription, variables: &[Variable]) {
    let listed_initial: BTreeSet<usize> = indices(&md.model_structure.initial_unknowns)
        .into_iter()
        .collect();
    let expected_initial: BTreeSet<usize> = positions(variables, |v| {
        (v.causality == Causality::Output
            && matches!(v.initial, Some(Initial::Calculated | Initial::Approx)))
            || v.causality == Causality::CalculatedParameter
    })
    .into_iter()
    .collect();
    if listed_initial != expected_initial {
        fail(&format!(
            "ModelStructure/InitialUnknowns lists {listed_initial:?}; expected {expected_initial:?}"
        ));
    }
}

/// LogCategories: every category has a name.
fn check_log_categories(md: &ModelDescription) {
    for category in md.log_categories.iter().flat_map(|c| &c.categories) {
        if category.name.is_empty() {
            fail("a log category has no name");
        }
    }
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
