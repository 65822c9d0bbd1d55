<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stair" guid="{5b1d7e42-9c3a-4f61-8e2d-a4c7b90f1e36}"
  description="Counter stepping up every second that ends the simulation at t_end within a step"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Stair" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and the end of the simulation"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.2"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="counter" valueReference="1" description="1 + floor(time)"
      causality="output" variability="discrete" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="t_end" valueReference="2" description="Time at which the FMU ends the simulation"
      causality="parameter" variability="fixed" initial="exact">
      <Real start="9"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
