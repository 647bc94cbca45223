//! The FMI 2.0 attributes of a variable as enums — its base type, causality, variability and
//! initial — with their XML spellings. Plain Rust without dependencies: `build.rs` includes
//! this same file (through `build/check.rs`) to read `modelDescription.xml` into these enums,
//! and the table it generates into `variables.rs` names their variants, so the build script
//! and the FMU share one definition.

/// FMI 2.0 base type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// The name used in the XML and in fmi2Get/Set function names.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

/// The causalities the FMU handles (FMI 2.0 also has `local` and `independent`: the build
/// refuses them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
}

impl Causality {
    pub const ALL: [Causality; 4] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Input,
        Causality::Output,
    ];

    /// The XML spelling.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }

    /// The causality with this XML spelling, if the FMU handles it.
    pub fn from_xml(xml: &str) -> Option<Causality> {
        Self::ALL.into_iter().find(|c| c.name() == xml)
    }
}

/// The FMI 2.0 variabilities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub const ALL: [Variability; 5] = [
        Variability::Constant,
        Variability::Fixed,
        Variability::Tunable,
        Variability::Discrete,
        Variability::Continuous,
    ];

    /// The XML spelling.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }

    /// The variability with this XML spelling, if it is FMI 2.0.
    pub fn from_xml(xml: &str) -> Option<Variability> {
        Self::ALL.into_iter().find(|v| v.name() == xml)
    }
}

/// The FMI 2.0 values of the `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub const ALL: [Initial; 3] = [Initial::Exact, Initial::Approx, Initial::Calculated];

    /// The XML spelling.
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }

    /// The initial with this XML spelling, if it is FMI 2.0.
    pub fn from_xml(xml: &str) -> Option<Initial> {
        Self::ALL.into_iter().find(|i| i.name() == xml)
    }
}
