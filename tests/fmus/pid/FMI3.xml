<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="pid"
  description="A PID law with a filtered derivative for three joints (continuous time)"
  generationTool="cosim tests (on the Reference FMUs' framework)"
  instantiationToken="{5C2E9A71-3D4B-4F08-A6C1-8E7B2D90F513}">

  <ModelExchange modelIdentifier="pid"/>

  <CoSimulation
    modelIdentifier="pid"
    canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize="1e-4"/>

  <UnitDefinitions>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="rad.s"/>
    <Unit name="N.m"/>
    <Unit name="N.m/rad"/>
    <Unit name="N.m.s/rad"/>
    <Unit name="N.m/(rad.s)"/>
    <Unit name="s"/>
  </UnitDefinitions>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="1e-3"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="q1" valueReference="1" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="q2" valueReference="2" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="q3" valueReference="3" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="qd1" valueReference="4" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="qd2" valueReference="5" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="qd3" valueReference="6" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="q_ref1" valueReference="7" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="q_ref2" valueReference="8" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="q_ref3" valueReference="9" causality="input" variability="continuous" start="0" unit="rad"/>
    <Float64 name="qd_ref1" valueReference="10" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="qd_ref2" valueReference="11" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="qd_ref3" valueReference="12" causality="input" variability="continuous" start="0" unit="rad/s"/>
    <Float64 name="tau1" valueReference="13" causality="output" variability="continuous" initial="calculated" unit="N.m"/>
    <Float64 name="tau2" valueReference="14" causality="output" variability="continuous" initial="calculated" unit="N.m"/>
    <Float64 name="tau3" valueReference="15" causality="output" variability="continuous" initial="calculated" unit="N.m"/>
    <Float64 name="z1" valueReference="16" causality="local" variability="continuous" initial="exact" start="0" unit="rad.s"/>
    <Float64 name="z2" valueReference="17" causality="local" variability="continuous" initial="exact" start="0" unit="rad.s"/>
    <Float64 name="z3" valueReference="18" causality="local" variability="continuous" initial="exact" start="0" unit="rad.s"/>
    <Float64 name="w1" valueReference="19" causality="local" variability="continuous" initial="exact" start="0" unit="rad"/>
    <Float64 name="w2" valueReference="20" causality="local" variability="continuous" initial="exact" start="0" unit="rad"/>
    <Float64 name="w3" valueReference="21" causality="local" variability="continuous" initial="exact" start="0" unit="rad"/>
    <Float64 name="der(z1)" valueReference="22" causality="local" variability="continuous" initial="calculated" unit="rad" derivative="16"/>
    <Float64 name="der(z2)" valueReference="23" causality="local" variability="continuous" initial="calculated" unit="rad" derivative="17"/>
    <Float64 name="der(z3)" valueReference="24" causality="local" variability="continuous" initial="calculated" unit="rad" derivative="18"/>
    <Float64 name="der(w1)" valueReference="25" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="19"/>
    <Float64 name="der(w2)" valueReference="26" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="20"/>
    <Float64 name="der(w3)" valueReference="27" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="21"/>
    <Float64 name="kp" valueReference="28" causality="parameter" variability="fixed" initial="exact" start="400" unit="N.m/rad"/>
    <Float64 name="kd" valueReference="29" causality="parameter" variability="fixed" initial="exact" start="40" unit="N.m.s/rad"/>
    <Float64 name="ki" valueReference="30" causality="parameter" variability="fixed" initial="exact" start="200" unit="N.m/(rad.s)"/>
    <Float64 name="kf" valueReference="31" causality="parameter" variability="fixed" initial="exact" start="30" unit="N.m/rad"/>
    <Float64 name="tf" valueReference="32" causality="parameter" variability="fixed" initial="exact" start="0.02" unit="s"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="13"/>
    <Output valueReference="14"/>
    <Output valueReference="15"/>
    <ContinuousStateDerivative valueReference="22"/>
    <ContinuousStateDerivative valueReference="23"/>
    <ContinuousStateDerivative valueReference="24"/>
    <ContinuousStateDerivative valueReference="25"/>
    <ContinuousStateDerivative valueReference="26"/>
    <ContinuousStateDerivative valueReference="27"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="27"/>
  </ModelStructure>

</fmiModelDescription>
