<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/fmus/dcmotor/dcmotor.c: the drive of three joints, FMI 3.0 co-simulation. -->
<fmiModelDescription fmiVersion="3.0" modelName="dcmotor" instantiationToken="{dcmotor-3}" description="DC motors with PI current loops and a DC-bus limit, three joints">
  <CoSimulation modelIdentifier="dcmotor" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="N.m"/><Unit name="rad/s"/><Unit name="A"/><Unit name="V"/><Unit name="Ohm"/><Unit name="H"/>
  </UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="tau_cmd1" valueReference="1" causality="input" variability="continuous" unit="N.m" start="0" description="torque command"/>
    <Float64 name="tau_cmd2" valueReference="2" causality="input" variability="continuous" unit="N.m" start="0" description="torque command"/>
    <Float64 name="tau_cmd3" valueReference="3" causality="input" variability="continuous" unit="N.m" start="0" description="torque command"/>
    <Float64 name="qd1" valueReference="11" causality="input" variability="continuous" unit="rad/s" start="0" description="joint velocity"/>
    <Float64 name="qd2" valueReference="12" causality="input" variability="continuous" unit="rad/s" start="0" description="joint velocity"/>
    <Float64 name="qd3" valueReference="13" causality="input" variability="continuous" unit="rad/s" start="0" description="joint velocity"/>
    <Float64 name="current_bias1" valueReference="21" causality="input" variability="continuous" unit="A" start="0" description="current-sensor bias"/>
    <Float64 name="current_bias2" valueReference="22" causality="input" variability="continuous" unit="A" start="0" description="current-sensor bias"/>
    <Float64 name="current_bias3" valueReference="23" causality="input" variability="continuous" unit="A" start="0" description="current-sensor bias"/>
    <Float64 name="bus_factor1" valueReference="31" causality="input" variability="continuous" start="1" description="fraction of the bus voltage left"/>
    <Float64 name="bus_factor2" valueReference="32" causality="input" variability="continuous" start="1" description="fraction of the bus voltage left"/>
    <Float64 name="bus_factor3" valueReference="33" causality="input" variability="continuous" start="1" description="fraction of the bus voltage left"/>
    <Float64 name="tau1" valueReference="101" causality="output" variability="continuous" unit="N.m" description="applied joint torque"/>
    <Float64 name="tau2" valueReference="102" causality="output" variability="continuous" unit="N.m" description="applied joint torque"/>
    <Float64 name="tau3" valueReference="103" causality="output" variability="continuous" unit="N.m" description="applied joint torque"/>
    <Float64 name="i1" valueReference="111" causality="output" variability="continuous" unit="A" description="winding current"/>
    <Float64 name="i2" valueReference="112" causality="output" variability="continuous" unit="A" description="winding current"/>
    <Float64 name="i3" valueReference="113" causality="output" variability="continuous" unit="A" description="winding current"/>
    <Float64 name="u1" valueReference="121" causality="output" variability="continuous" unit="V" description="applied voltage"/>
    <Float64 name="u2" valueReference="122" causality="output" variability="continuous" unit="V" description="applied voltage"/>
    <Float64 name="u3" valueReference="123" causality="output" variability="continuous" unit="V" description="applied voltage"/>
    <Float64 name="R" valueReference="201" causality="parameter" variability="fixed" unit="Ohm" start="1.2"/>
    <Float64 name="L" valueReference="202" causality="parameter" variability="fixed" unit="H" start="0.002"/>
    <Float64 name="kt" valueReference="203" causality="parameter" variability="fixed" start="0.2"/>
    <Float64 name="ke" valueReference="204" causality="parameter" variability="fixed" start="0.2"/>
    <Float64 name="gear" valueReference="205" causality="parameter" variability="fixed" start="100.0"/>
    <Float64 name="efficiency" valueReference="206" causality="parameter" variability="fixed" start="0.9"/>
    <Float64 name="bus" valueReference="207" causality="parameter" variability="fixed" unit="V" start="48.0"/>
    <Float64 name="kp" valueReference="208" causality="parameter" variability="fixed" start="12.566370614359172"/>
    <Float64 name="ki" valueReference="209" causality="parameter" variability="fixed" start="7539.822368615503"/>
    <Float64 name="resolution" valueReference="210" causality="parameter" variability="fixed" unit="A" start="0.0"/>
    <Float64 name="fail_after" valueReference="211" causality="parameter" variability="fixed" start="INF" description="fmi3DoStep fails from this time on (s)"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="101"/>
    <Output valueReference="102"/>
    <Output valueReference="103"/>
    <Output valueReference="111"/>
    <Output valueReference="112"/>
    <Output valueReference="113"/>
    <Output valueReference="121"/>
    <Output valueReference="122"/>
    <Output valueReference="123"/>
  </ModelStructure>
</fmiModelDescription>
