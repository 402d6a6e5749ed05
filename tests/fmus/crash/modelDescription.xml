<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="crash" instantiationToken="{crash}">
  <CoSimulation modelIdentifier="crash"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="tau1" valueReference="1" causality="input" variability="continuous" start="0"/>
    <Float64 name="tau2" valueReference="2" causality="input" variability="continuous" start="0"/>
    <Float64 name="tau3" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Float64 name="q1" valueReference="1001" causality="output" variability="continuous"/>
    <Float64 name="q2" valueReference="1002" causality="output" variability="continuous"/>
    <Float64 name="q3" valueReference="1003" causality="output" variability="continuous"/>
    <Float64 name="qd1" valueReference="2001" causality="output" variability="continuous"/>
    <Float64 name="qd2" valueReference="2002" causality="output" variability="continuous"/>
    <Float64 name="qd3" valueReference="2003" causality="output" variability="continuous"/>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
