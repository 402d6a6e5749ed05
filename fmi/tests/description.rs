//! Reading `modelDescription.xml`: one in the Reference FMUs' form, and
//! the descriptions refused with what is wrong.

use fmi::{Causality, ModelDescription};

/// A model description written after the Modelica Reference FMUs'
/// Dahlquist in FMI 3.0 (its interfaces, variables and experiment; not a
/// copy of the file): both interfaces, a derivative, a parameter.
const DAHLQUIST: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="Dahlquist"
  description="This model implements the Dahlquist test equation."
  generationTool="Reference FMUs (development build)"
  instantiationToken="{221063D2-EF4A-45FE-B954-B5BFEEA9A59B}">
  <ModelExchange modelIdentifier="Dahlquist" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <CoSimulation modelIdentifier="Dahlquist" canGetAndSetFMUState="true" canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true" providesIntermediateUpdate="true" canReturnEarlyAfterIntermediateUpdate="true" fixedInternalStepSize="0.1" hasEventMode="true"/>
  <LogCategories>
    <Category name="logEvents" description="Log events"/>
    <Category name="logStatusError" description="Log error messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="exact" start="1" description="the only state"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" initial="calculated" derivative="1"/>
    <Float64 name="k" valueReference="3" causality="parameter" variability="fixed" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <ContinuousStateDerivative valueReference="2"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
"#;

#[test]
fn the_reference_dahlquist_description_is_read() {
    let md = ModelDescription::parse(DAHLQUIST).unwrap();
    assert_eq!((md.fmi_version.as_str(), md.model_name.as_str()), ("3.0", "Dahlquist"));
    assert_eq!(md.instantiation_token, "{221063D2-EF4A-45FE-B954-B5BFEEA9A59B}");
    assert_eq!(md.co_simulation.as_deref(), Some("Dahlquist"));
    assert_eq!(md.model_exchange.as_deref(), Some("Dahlquist"));
    let names: Vec<_> = md.float64.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["time", "x", "der(x)", "k"]);
    let k = md.variable("k").unwrap();
    assert_eq!((k.reference, k.causality, k.start), (3, Causality::Parameter, Some(1.0)));
    assert_eq!(md.variable("x").unwrap().causality, Causality::Output);
    assert_eq!(md.variable("der(x)").unwrap().causality, Causality::Other);
    assert!(md.variable("y").is_none());
}

#[test]
fn a_description_that_does_not_parse_or_is_not_fmi_2_or_3_is_refused_saying_why() {
    let cases = [
        (&DAHLQUIST[..400], "does not parse"),
        ("<fmiModelDescription fmiVersion=\"3.0\"><Float64 name=\"x\"/></fmiModelDescription>", "variable x: no valueReference"),
        (
            "<fmiModelDescription fmiVersion=\"3.0\"><Float64 name=\"x\" valueReference=\"1\" start=\"one\"/></fmiModelDescription>",
            "start \"one\"",
        ),
        ("<fmiModelDescription fmiVersion=\"1.0\" modelName=\"m\"/>", "fmiVersion 1.0: cosim reads FMI 2.0 and 3.0 FMUs"),
        (
            "<fmiModelDescription fmiVersion=\"2.0\" numberOfEventIndicators=\"two\"/>",
            "numberOfEventIndicators \"two\" is not a whole number",
        ),
        ("<other/>", "not fmiModelDescription"),
        ("", "no fmiModelDescription"),
    ];
    for (xml, expected) in cases {
        let e = ModelDescription::parse(xml).unwrap_err().to_string();
        assert!(e.contains(expected), "{xml:?}: {e}");
    }
}

#[test]
fn the_reference_dahlquist_fmi2_description_is_read_as_the_fmi3_one() {
    let xml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fmus/reference/Dahlquist/FMI2.xml")).unwrap();
    let two = ModelDescription::parse(&xml).unwrap();
    let three = ModelDescription::parse(DAHLQUIST).unwrap();
    assert!(two.is_fmi2() && !three.is_fmi2());
    assert_eq!(two.instantiation_token, three.instantiation_token, "the guid");
    assert_eq!((two.co_simulation.as_deref(), two.model_exchange.as_deref()), (Some("Dahlquist"), Some("Dahlquist")));
    // FMI 2.0 numbers its variables from 1 in ModelStructure, but the value references are the same.
    let named = |md: &ModelDescription| md.float64.iter().map(|v| (v.name.clone(), v.reference, v.causality, v.start)).collect::<Vec<_>>();
    assert_eq!(named(&two), named(&three));
    assert_eq!(two.sizes2, Some((1, 0)), "one state (Derivatives), no event indicators");
    let vdp = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fmus/reference/VanDerPol/FMI2.xml")).unwrap();
    assert_eq!(ModelDescription::parse(&vdp).unwrap().sizes2, Some((2, 0)));
}
