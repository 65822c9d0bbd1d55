<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Clocked3" instantiationToken="{5b0e7c3a-9d21-4f68-b3c4-7a1e2d9f0c56}"
  description="Clocked counter: a periodic input clock, a triggered output clock and a triggered input clock"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Clocked3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Clock name="tick" valueReference="1" causality="input" variability="discrete" intervalVariability="constant"
      intervalDecimal="0.2" shiftDecimal="0.1" description="Periodic input clock: counts and samples u"/>
    <Clock name="every3" valueReference="2" causality="output" variability="discrete" intervalVariability="triggered"
      clocks="1" description="Output clock raised at every every-th tick"/>
    <Clock name="trigger" valueReference="3" causality="input" variability="discrete" intervalVariability="triggered"
      description="Triggered input clock: counts its activations"/>
    <Float64 name="u" valueReference="4" causality="input" variability="continuous" start="1"
      description="Sampled into sum at each tick"/>
    <Int32 name="count" valueReference="5" causality="output" variability="discrete" clocks="1" initial="exact" start="0"
      description="Ticks of tick"/>
    <Float64 name="sum" valueReference="6" causality="output" variability="discrete" clocks="1" initial="exact" start="0"
      description="Sum of u at the ticks of tick"/>
    <Int32 name="batches" valueReference="7" causality="output" variability="discrete" clocks="2" initial="exact" start="0"
      description="count / every at the ticks of every3"/>
    <Int32 name="triggered" valueReference="8" causality="output" variability="discrete" clocks="3" initial="exact"
      start="0" description="Activations of trigger"/>
    <Int32 name="every" valueReference="9" causality="parameter" variability="fixed" start="3"
      description="Ticks per activation of every3"/>
    <Clock name="alarm" valueReference="10" causality="output" variability="discrete" intervalVariability="triggered"
      description="Output clock raised by doStep (eventHandlingNeeded) every alarm_every steps"/>
    <Int32 name="alarms" valueReference="11" causality="output" variability="discrete" clocks="10" initial="exact"
      start="0" description="Activations of alarm"/>
    <Int32 name="alarm_every" valueReference="12" causality="parameter" variability="fixed" start="4"
      description="Steps per activation of alarm"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="10" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
