<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Sampler3" instantiationToken="{c7d2a4f0-1b3e-4c59-8a6d-2e9f0b7c5d18}"
  description="Integrator sampled and held at periodic time events (Event Mode, early return)"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Sampler3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="true" mightReturnEarlyFromDoStep="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="1" description="Rate of x"/>
    <Float64 name="x" valueReference="2" causality="output" variability="continuous" initial="exact" start="0"
      description="Integral of u"/>
    <Float64 name="held" valueReference="3" causality="output" variability="discrete" initial="exact" start="0"
      description="x at the last sample">
      <Alias name="sample" description="Another name of held"/>
    </Float64>
    <Int32 name="samples" valueReference="4" causality="output" variability="discrete" initial="exact" start="0"
      description="Number of samples taken"/>
    <Float64 name="period" valueReference="5" causality="parameter" variability="fixed" start="0.25"
      description="Time between samples"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
