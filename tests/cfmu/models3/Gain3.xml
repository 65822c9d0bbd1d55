<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Gain3" instantiationToken="{3b1f7e2a-9c4d-4e5f-8a6b-0c1d2e3f4a51}"
  description="Array gain y = k u and matrix product My = M u[1:2]" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Gain3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" start="1 -2 3" description="Input vector">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="y" valueReference="2" causality="output" initial="calculated" description="y = k u">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="k" valueReference="3" causality="parameter" variability="fixed" start="2" description="Gain"/>
    <Int32 name="count" valueReference="4" causality="output" variability="discrete" initial="exact" start="0"
      description="Number of steps taken"/>
    <Boolean name="positive" valueReference="5" causality="output" variability="discrete" initial="calculated"
      description="y[1] &gt; 0"/>
    <Float64 name="M" valueReference="6" causality="parameter" variability="fixed" start="1 2 3 4"
      description="2x2 matrix, row-major">
      <Dimension start="2"/>
      <Dimension start="2"/>
    </Float64>
    <Float64 name="My" valueReference="7" causality="output" initial="calculated" description="My = M u[1:2]">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1"/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies="1"/>
    <Output valueReference="7" dependencies="1"/>
    <InitialUnknown valueReference="2" dependencies="1 3"/>
    <InitialUnknown valueReference="5" dependencies="1 3"/>
    <InitialUnknown valueReference="7" dependencies="1 6"/>
  </ModelStructure>
</fmiModelDescription>
