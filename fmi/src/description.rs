//! `modelDescription.xml` of an FMI 3.0 FMU: what cosim reads of it.

use quick_xml::events::{BytesStart, Event};

/// Why a model description was refused.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// Not well-formed XML.
    #[error("modelDescription.xml does not parse: {0}")]
    Xml(String),
    /// Well-formed, but not what FMI 3.0 requires.
    #[error("modelDescription.xml: {0}")]
    Invalid(String),
}

/// A variable's causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the master.
    Input,
    /// Read by the master.
    Output,
    /// Set before initialisation.
    Parameter,
    /// `time`.
    Independent,
    /// Anything else (local, calculated parameter, structural parameter).
    Other,
}

/// A `Float64` variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Float64 {
    /// Its name.
    pub name: String,
    /// Its value reference.
    pub reference: u32,
    /// Its causality.
    pub causality: Causality,
    /// Its unit, if declared.
    pub unit: Option<String>,
    /// Its start value, if declared.
    pub start: Option<f64>,
}

/// What cosim reads of a model description.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`.
    pub instantiation_token: String,
    /// The co-simulation interface's `modelIdentifier`; `None`: the FMU offers no co-simulation.
    pub co_simulation: Option<String>,
    /// The model-exchange interface's `modelIdentifier`; `None`: the FMU offers no model exchange.
    pub model_exchange: Option<String>,
    /// The `Float64` variables.
    pub float64: Vec<Float64>,
    /// The names of the variables of other types.
    pub other: Vec<String>,
}

impl ModelDescription {
    /// Parses `xml`.
    pub fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut md: Option<ModelDescription> = None;
        loop {
            let event = reader.read_event().map_err(|e| DescriptionError::Xml(format!("at byte {}: {e}", reader.error_position())))?;
            let (Event::Start(e) | Event::Empty(e)) = event else {
                if matches!(event, Event::Eof) {
                    break;
                }
                continue;
            };
            let tag = e.local_name().as_ref().to_vec();
            let attr = |name: &str| attribute(&e, name);
            match (tag.as_slice(), md.as_mut()) {
                (b"fmiModelDescription", None) => {
                    md = Some(ModelDescription {
                        fmi_version: attr("fmiVersion")?.ok_or_else(|| invalid("fmiModelDescription has no fmiVersion"))?,
                        model_name: attr("modelName")?.unwrap_or_default(),
                        instantiation_token: attr("instantiationToken")?.unwrap_or_default(),
                        co_simulation: None,
                        model_exchange: None,
                        float64: Vec::new(),
                        other: Vec::new(),
                    })
                }
                (b"fmiModelDescription", Some(_)) => return Err(invalid("two fmiModelDescription elements")),
                (_, None) => return Err(invalid("the root element is not fmiModelDescription")),
                (b"CoSimulation", Some(md)) => {
                    md.co_simulation = Some(attr("modelIdentifier")?.ok_or_else(|| invalid("CoSimulation has no modelIdentifier"))?)
                }
                (b"ModelExchange", Some(md)) => {
                    md.model_exchange = Some(attr("modelIdentifier")?.ok_or_else(|| invalid("ModelExchange has no modelIdentifier"))?)
                }
                (b"Float64", Some(md)) => {
                    let name = attr("name")?.ok_or_else(|| invalid("a Float64 variable has no name"))?;
                    let reference = attr("valueReference")?
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| invalid(&format!("variable {name}: no valueReference, or not a whole number")))?;
                    let causality = match attr("causality")?.as_deref() {
                        Some("input") => Causality::Input,
                        Some("output") => Causality::Output,
                        Some("parameter") => Causality::Parameter,
                        Some("independent") => Causality::Independent,
                        _ => Causality::Other,
                    };
                    let start = match attr("start")? {
                        Some(v) => Some(v.trim().parse().map_err(|_| invalid(&format!("variable {name}: start {v:?} is not a number")))?),
                        None => None,
                    };
                    md.float64.push(Float64 { name, reference, causality, unit: attr("unit")?, start });
                }
                (
                    b"Float32" | b"Int8" | b"UInt8" | b"Int16" | b"UInt16" | b"Int32" | b"UInt32" | b"Int64" | b"UInt64" | b"Boolean"
                    | b"String" | b"Binary" | b"Clock" | b"Enumeration",
                    Some(md),
                ) if reader_in_variables(&e) => {
                    if let Some(name) = attr("name")? {
                        md.other.push(name);
                    }
                }
                _ => {}
            }
        }
        let md = md.ok_or_else(|| invalid("no fmiModelDescription element"))?;
        if !md.fmi_version.starts_with("3.") {
            return Err(invalid(&format!("fmiVersion {}: cosim reads FMI 3.0 FMUs (FMI 2.0 is not supported yet)", md.fmi_version)));
        }
        Ok(md)
    }

    /// The `Float64` variable `name`.
    pub fn variable(&self, name: &str) -> Option<&Float64> {
        self.float64.iter().find(|v| v.name == name)
    }
}

/// Variables carry a name; the other elements of these names (none in FMI 3.0) do not.
fn reader_in_variables(e: &BytesStart) -> bool {
    e.attributes().flatten().any(|a| a.key.as_ref() == b"valueReference")
}

fn attribute(e: &BytesStart, name: &str) -> Result<Option<String>, DescriptionError> {
    for a in e.attributes() {
        let a = a.map_err(|err| DescriptionError::Xml(err.to_string()))?;
        if a.key.as_ref() == name.as_bytes() {
            return a.unescape_value().map(|v| Some(v.into_owned())).map_err(|err| DescriptionError::Xml(err.to_string()));
        }
    }
    Ok(None)
}

fn invalid(what: &str) -> DescriptionError {
    DescriptionError::Invalid(what.to_string())
}
