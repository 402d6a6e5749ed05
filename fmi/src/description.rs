//! `modelDescription.xml` of an FMI 2.0 or 3.0 FMU: what cosim reads of
//! it. FMI 2.0's `ScalarVariable` with a `Real` child is read as a
//! `Float64`, its `guid` as the instantiation token.

use quick_xml::events::{BytesStart, Event};

/// Why a model description was refused.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// Not well-formed XML.
    #[error("modelDescription.xml does not parse: {0}")]
    Xml(String),
    /// Well-formed, but not what FMI requires.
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
    /// `instantiationToken` (FMI 3.0), `guid` (FMI 2.0).
    pub instantiation_token: String,
    /// The co-simulation interface's `modelIdentifier`; `None`: the FMU offers no co-simulation.
    pub co_simulation: Option<String>,
    /// The model-exchange interface's `modelIdentifier`; `None`: the FMU offers no model exchange.
    pub model_exchange: Option<String>,
    /// The `Float64` variables.
    pub float64: Vec<Float64>,
    /// The names of the variables of other types.
    pub other: Vec<String>,
    /// FMI 2.0, which has no call for them: the continuous states (the
    /// `ModelStructure`'s `Derivatives`) and `numberOfEventIndicators`.
    pub sizes2: Option<(usize, usize)>,
}

impl ModelDescription {
    /// Whether it is an FMI 2.0 model description.
    pub fn is_fmi2(&self) -> bool {
        self.fmi_version.starts_with("2.")
    }
}

/// An FMI 2.0 `ScalarVariable` whose type element is not read yet.
struct Scalar {
    name: String,
    reference: u32,
    causality: Causality,
}

impl ModelDescription {
    /// Parses `xml`.
    pub fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut md: Option<ModelDescription> = None;
        // FMI 2.0: the open ScalarVariable, and whether inside <Derivatives>.
        let (mut scalar, mut in_derivatives, mut states) = (None::<Scalar>, false, 0);
        loop {
            let event = reader.read_event().map_err(|e| DescriptionError::Xml(format!("at byte {}: {e}", reader.error_position())))?;
            let (e, empty) = match event {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(e) => {
                    match e.local_name().as_ref() {
                        b"ScalarVariable" => scalar = None,
                        b"Derivatives" => in_derivatives = false,
                        _ => {}
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let tag = e.local_name().as_ref().to_vec();
            let attr = |name: &str| attribute(&e, name);
            let fmi2 = md.as_ref().is_some_and(|m| m.is_fmi2());
            match (tag.as_slice(), md.as_mut()) {
                (b"fmiModelDescription", None) => {
                    let fmi_version = attr("fmiVersion")?.ok_or_else(|| invalid("fmiModelDescription has no fmiVersion"))?;
                    let v2 = fmi_version.starts_with("2.");
                    let indicators = match attr("numberOfEventIndicators")? {
                        Some(n) => {
                            n.trim().parse().map_err(|_| invalid(&format!("numberOfEventIndicators {n:?} is not a whole number")))?
                        }
                        None => 0,
                    };
                    md = Some(ModelDescription {
                        fmi_version,
                        model_name: attr("modelName")?.unwrap_or_default(),
                        instantiation_token: attr(if v2 { "guid" } else { "instantiationToken" })?.unwrap_or_default(),
                        co_simulation: None,
                        model_exchange: None,
                        float64: Vec::new(),
                        other: Vec::new(),
                        sizes2: v2.then_some((0, indicators)),
                    })
                }
                (b"ScalarVariable", Some(_)) if fmi2 => {
                    let name = attr("name")?.ok_or_else(|| invalid("a ScalarVariable has no name"))?;
                    let reference = whole_reference(&name, attr("valueReference")?)?;
                    scalar = Some(Scalar { name, reference, causality: causality(attr("causality")?.as_deref()) });
                    if empty {
                        return Err(invalid(&format!("variable {}: no type element", scalar.map(|s| s.name).unwrap_or_default())));
                    }
                }
                (b"Real", Some(md)) if fmi2 && scalar.is_some() => {
                    let Scalar { name, reference, causality } = scalar.take().expect("checked");
                    let start = start_value(&name, attr("start")?)?;
                    md.float64.push(Float64 { name, reference, causality, unit: attr("unit")?, start });
                }
                (b"Integer" | b"Boolean" | b"String" | b"Enumeration", Some(md)) if fmi2 && scalar.is_some() => {
                    md.other.push(scalar.take().expect("checked").name);
                }
                (b"Derivatives", Some(_)) if fmi2 => in_derivatives = !empty,
                (b"Unknown", Some(_)) if in_derivatives => states += 1,
                (b"fmiModelDescription", Some(_)) => return Err(invalid("two fmiModelDescription elements")),
                (_, None) => return Err(invalid("the root element is not fmiModelDescription")),
                (b"CoSimulation", Some(md)) => {
                    md.co_simulation = Some(attr("modelIdentifier")?.ok_or_else(|| invalid("CoSimulation has no modelIdentifier"))?)
                }
                (b"ModelExchange", Some(md)) => {
                    md.model_exchange = Some(attr("modelIdentifier")?.ok_or_else(|| invalid("ModelExchange has no modelIdentifier"))?)
                }
                (b"Float64", Some(md)) if !fmi2 => {
                    let name = attr("name")?.ok_or_else(|| invalid("a Float64 variable has no name"))?;
                    let reference = whole_reference(&name, attr("valueReference")?)?;
                    let causality = causality(attr("causality")?.as_deref());
                    let start = start_value(&name, attr("start")?)?;
                    md.float64.push(Float64 { name, reference, causality, unit: attr("unit")?, start });
                }
                (
                    b"Float32" | b"Int8" | b"UInt8" | b"Int16" | b"UInt16" | b"Int32" | b"UInt32" | b"Int64" | b"UInt64" | b"Boolean"
                    | b"String" | b"Binary" | b"Clock" | b"Enumeration",
                    Some(md),
                ) if !fmi2 && reader_in_variables(&e) => {
                    if let Some(name) = attr("name")? {
                        md.other.push(name);
                    }
                }
                _ => {}
            }
        }
        let mut md = md.ok_or_else(|| invalid("no fmiModelDescription element"))?;
        if !md.fmi_version.starts_with("3.") && !md.is_fmi2() {
            return Err(invalid(&format!("fmiVersion {}: cosim reads FMI 2.0 and 3.0 FMUs", md.fmi_version)));
        }
        if let Some((nx, _)) = md.sizes2.as_mut() {
            *nx = states;
        }
        Ok(md)
    }

    /// The `Float64` variable `name`.
    pub fn variable(&self, name: &str) -> Option<&Float64> {
        self.float64.iter().find(|v| v.name == name)
    }
}

fn causality(value: Option<&str>) -> Causality {
    match value {
        Some("input") => Causality::Input,
        Some("output") => Causality::Output,
        Some("parameter") => Causality::Parameter,
        Some("independent") => Causality::Independent,
        _ => Causality::Other,
    }
}

fn whole_reference(name: &str, value: Option<String>) -> Result<u32, DescriptionError> {
    value.and_then(|v| v.trim().parse().ok()).ok_or_else(|| invalid(&format!("variable {name}: no valueReference, or not a whole number")))
}

fn start_value(name: &str, value: Option<String>) -> Result<Option<f64>, DescriptionError> {
    match value {
        Some(v) => Ok(Some(v.trim().parse().map_err(|_| invalid(&format!("variable {name}: start {v:?} is not a number")))?)),
        None => Ok(None),
    }
}

/// FMI 3.0's variables carry a value reference; other elements of these names (none in FMI 3.0) do not.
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
