<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Integrators3" instantiationToken="{e3b8c1d5-6f2a-4d97-a0c4-9b7e5f1d2c68}"
  description="n integrators, n a structural parameter" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Integrators3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2" min="1" max="8"
      description="Number of integrators"/>
    <Float64 name="u" valueReference="2" causality="input" variability="continuous" start="1" description="Rates">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="k" valueReference="3" causality="parameter" variability="fixed" start="1" description="Gains">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="x" valueReference="4" causality="output" variability="continuous" initial="exact" start="0"
      description="Integrals of k u">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="total" valueReference="5" causality="output" variability="continuous" description="Sum of x"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="5" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
