<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="motor"
  description="One joint's DC motor and PI current loop (continuous time)"
  generationTool="cosim tests (on the Reference FMUs' framework)"
  instantiationToken="{0B7D3F4E-8A21-4C6B-9E55-2F1A7C3D9B84}">

  <ModelExchange modelIdentifier="motor"/>

  <CoSimulation
    modelIdentifier="motor"
    canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize="5e-5"/>

  <UnitDefinitions>
    <Unit name="A"/>
    <Unit name="A/s"/>
    <Unit name="A.s"/>
    <Unit name="V"/>
    <Unit name="N.m"/>
    <Unit name="rad/s"/>
    <Unit name="Ohm"/>
    <Unit name="H"/>
    <Unit name="N.m/A"/>
    <Unit name="V.s/rad"/>
    <Unit name="V/A"/>
    <Unit name="V/(A.s)"/>
  </UnitDefinitions>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="5e-5"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="i1" valueReference="1" causality="output" variability="continuous" initial="exact" start="0" unit="A"/>
    <Float64 name="z1" valueReference="2" causality="local" variability="continuous" initial="exact" start="0" unit="A.s"/>
    <Float64 name="der(i1)" valueReference="3" causality="local" variability="continuous" initial="calculated" unit="A/s" derivative="1"/>
    <Float64 name="der(z1)" valueReference="4" causality="local" variability="continuous" initial="calculated" unit="A" derivative="2"/>
    <Float64 name="tau_cmd1" valueReference="5" causality="input" variability="continuous" start="0" unit="N.m"/>
    <Float64 name="qd1" valueReference="6" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="tau1" valueReference="7" causality="output" variability="continuous" initial="calculated" unit="N.m"/>
    <Float64 name="u1" valueReference="8" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="R" valueReference="9" causality="parameter" variability="fixed" initial="exact" start="1.2" unit="Ohm"/>
    <Float64 name="L" valueReference="10" causality="parameter" variability="fixed" initial="exact" start="2e-3" unit="H"/>
    <Float64 name="kt" valueReference="11" causality="parameter" variability="fixed" initial="exact" start="0.2" unit="N.m/A"/>
    <Float64 name="ke" valueReference="12" causality="parameter" variability="fixed" initial="exact" start="0.2" unit="V.s/rad"/>
    <Float64 name="gear" valueReference="13" causality="parameter" variability="fixed" initial="exact" start="100"/>
    <Float64 name="efficiency" valueReference="14" causality="parameter" variability="fixed" initial="exact" start="0.9"/>
    <Float64 name="bus" valueReference="15" causality="parameter" variability="fixed" initial="exact" start="48" unit="V"/>
    <Float64 name="kp" valueReference="16" causality="parameter" variability="fixed" initial="exact" start="12.566370614359172" unit="V/A"/>
    <Float64 name="ki" valueReference="17" causality="parameter" variability="fixed" initial="exact" start="7539.822368615503" unit="V/(A.s)"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <ContinuousStateDerivative valueReference="3"/>
    <ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
  </ModelStructure>

</fmiModelDescription>
