<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/fmus/pd/pd.c: a PD law for three joints, FMI 3.0 co-simulation. -->
<fmiModelDescription fmiVersion="3.0" modelName="pd" instantiationToken="{pd-3}" description="PD law, three joints">
  <CoSimulation modelIdentifier="pd" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="q1" valueReference="1" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="q2" valueReference="2" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="q3" valueReference="3" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="qd1" valueReference="11" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="qd2" valueReference="12" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="qd3" valueReference="13" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="q_ref1" valueReference="21" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="q_ref2" valueReference="22" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="q_ref3" valueReference="23" causality="input" variability="continuous" unit="rad" start="0"/>
    <Float64 name="qd_ref1" valueReference="31" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="qd_ref2" valueReference="32" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="qd_ref3" valueReference="33" causality="input" variability="continuous" unit="rad/s" start="0"/>
    <Float64 name="tau1" valueReference="101" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="tau2" valueReference="102" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="tau3" valueReference="103" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="s1" valueReference="111" causality="output" variability="continuous"/>
    <Float64 name="s2" valueReference="112" causality="output" variability="continuous"/>
    <Float64 name="s3" valueReference="113" causality="output" variability="continuous"/>
    <Float64 name="kp" valueReference="201" causality="parameter" variability="fixed" start="100"/>
    <Float64 name="kd" valueReference="202" causality="parameter" variability="fixed" start="20"/>
    <Float64 name="fail_after" valueReference="203" causality="parameter" variability="fixed" start="INF"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="101"/>
    <Output valueReference="102"/>
    <Output valueReference="103"/>
    <Output valueReference="111"/>
    <Output valueReference="112"/>
    <Output valueReference="113"/>
  </ModelStructure>
</fmiModelDescription>
