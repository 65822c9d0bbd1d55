<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="VanDerPol3" instantiationToken="{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c32}"
  description="Van der Pol oscillator (FMI 3.0 Model Exchange and Co-Simulation)"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="VanDerPol3" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <CoSimulation modelIdentifier="VanDerPol3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="x0" valueReference="1" causality="output" variability="continuous" initial="exact" start="2" description="First state"/>
    <Float64 name="der(x0)" valueReference="2" causality="local" variability="continuous" initial="calculated" derivative="1" description="Derivative of x0"/>
    <Float64 name="x1" valueReference="3" causality="output" variability="continuous" initial="exact" start="0" description="Second state"/>
    <Float64 name="der(x1)" valueReference="4" causality="local" variability="continuous" initial="calculated" derivative="3" description="Derivative of x1"/>
    <Float64 name="mu" valueReference="5" causality="parameter" variability="fixed" start="1" description="Damping"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies="3"/>
    <ContinuousStateDerivative valueReference="4" dependencies="1 3"/>
    <InitialUnknown valueReference="2" dependencies="3"/>
    <InitialUnknown valueReference="4" dependencies="1 3 5"/>
  </ModelStructure>
</fmiModelDescription>
