<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="rotor"
  description="A rotor: J q1'' = tau1"
  generationTool="cosim tests (on the Reference FMUs' framework)"
  instantiationToken="{6C1E3A52-2D7B-4F0E-9C1A-5B2E8D4F7A10}">

  <ModelExchange modelIdentifier="rotor"/>

  <CoSimulation
    modelIdentifier="rotor"
    canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize="1e-4"/>

  <UnitDefinitions>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="rad/s2"/>
    <Unit name="N.m"/>
    <Unit name="kg.m2"/>
  </UnitDefinitions>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="1e-4"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="q1" valueReference="1" causality="output" variability="continuous" initial="exact" start="0.3" unit="rad"/>
    <Float64 name="qd1" valueReference="2" causality="output" variability="continuous" initial="exact" start="0" unit="rad/s" derivative="1"/>
    <Float64 name="der(qd1)" valueReference="3" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="2"/>
    <Float64 name="tau1" valueReference="4" causality="input" variability="continuous" start="0" unit="N.m"/>
    <Float64 name="J" valueReference="5" causality="parameter" variability="fixed" initial="exact" start="0.225" unit="kg.m2"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <ContinuousStateDerivative valueReference="2"/>
    <ContinuousStateDerivative valueReference="3"/>
    <InitialUnknown valueReference="3"/>
  </ModelStructure>

</fmiModelDescription>
