<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Lag3" instantiationToken="{5d2a8c41-7e3b-4f9a-b1c6-2e4f6a8b0d73}"
  description="First-order lag y' = (u - y) / T" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Lag3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" start="1" description="Input"/>
    <Float64 name="y" valueReference="2" causality="output" initial="exact" start="0" description="Lag state"/>
    <Float64 name="T" valueReference="3" causality="parameter" variability="fixed" start="0.5" min="1e-9"
      unit="s" description="Time constant"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
