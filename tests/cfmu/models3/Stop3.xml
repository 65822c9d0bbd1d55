<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Stop3" instantiationToken="{9e6b3d18-4a2c-4b7e-9f05-6c8d1a2b3e94}"
  description="Step counter that ends the simulation at t_end (terminateSimulation)" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Stop3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Int32 name="count" valueReference="1" causality="output" variability="discrete" initial="exact" start="0"
      description="Number of steps taken"/>
    <Float64 name="t_end" valueReference="2" causality="parameter" variability="fixed" start="1"
      description="Time at which the FMU ends the simulation"/>
    <Boolean name="fail" valueReference="3" causality="parameter" variability="fixed" start="false"
      description="Fail with fmi3Error at t_end instead"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
