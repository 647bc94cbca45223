//! The parts of `modelDescription/modelDescription.xml` the build reads, as serde types: the
//! root's attributes, CoSimulation, UnitDefinitions, LogCategories, ModelVariables (each
//! ScalarVariable with its Real, Integer, Boolean or String element) and ModelStructure. Only
//! parsed here; `check.rs` says what is allowed.

use serde::Deserialize;

#[derive(Deserialize)]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions", default)]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories", default)]
    pub log_categories: Option<LogCategories>,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

#[derive(Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: Option<bool>,
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: Option<bool>,
}

#[derive(Deserialize)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

#[derive(Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
}

#[derive(Deserialize)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

#[derive(Deserialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@description", default)]
    pub description: String,
}

#[derive(Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

#[derive(Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@causality", default)]
    pub causality: Option<String>,
    #[serde(rename = "@variability", default)]
    pub variability: Option<String>,
    #[serde(rename = "@initial", default)]
    pub initial: Option<String>,
    #[serde(rename = "@description", default)]
    pub description: String,
    #[serde(rename = "Real", default)]
    pub real: Option<TypeAttributes>,
    #[serde(rename = "Integer", default)]
    pub integer: Option<TypeAttributes>,
    #[serde(rename = "Boolean", default)]
    pub boolean: Option<TypeAttributes>,
    #[serde(rename = "String", default)]
    pub string: Option<TypeAttributes>,
}

#[derive(Deserialize)]
pub struct TypeAttributes {
    #[serde(rename = "@start", default)]
    pub start: Option<String>,
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
    #[serde(rename = "@min", default)]
    pub min: Option<String>,
    #[serde(rename = "@max", default)]
    pub max: Option<String>,
}

#[derive(Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", default)]
    pub outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", default)]
    pub initial_unknowns: Option<Unknowns>,
}

#[derive(Deserialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<UnknownIndex>,
}

#[derive(Deserialize)]
pub struct UnknownIndex {
    #[serde(rename = "@index")]
    pub index: usize,
    #[serde(rename = "@dependencies", default)]
    pub dependencies: Option<String>,
}
