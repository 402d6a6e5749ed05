<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="rotor"
  description="A rotor: J q1'' = tau1"
  generationTool="cosim tests (on the Reference FMUs' framework)"
  guid="{6C1E3A52-2D7B-4F0E-9C1A-5B2E8D4F7A10}"
  numberOfEventIndicators="0">

  <ModelExchange modelIdentifier="rotor"/>

  <CoSimulation modelIdentifier="rotor" canHandleVariableCommunicationStepSize="true"/>

  <UnitDefinitions>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="rad/s2"/>
    <Unit name="N.m"/>
    <Unit name="kg.m2"/>
  </UnitDefinitions>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="1e-4"/>

  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="q1" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real start="0.3" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="qd1" valueReference="2" causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="rad/s" derivative="2"/>
    </ScalarVariable>
    <ScalarVariable name="der(qd1)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="tau1" valueReference="4" causality="input" variability="continuous">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="J" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.225" unit="kg.m2"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3"/>
      <Unknown index="4"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
