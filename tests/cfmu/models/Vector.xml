<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Vector" guid="{7c1e2d3a-4b5f-4e6a-9d8c-1f2e3a4b5c06}"
  description="y = u[1] + u[2] + u[3]" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Vector" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u[1]" valueReference="1" description="Input, element 1" causality="input" variability="continuous">
      <Real start="1"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="u[2]" valueReference="2" description="Input, element 2" causality="input" variability="continuous">
      <Real start="2"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="u[3]" valueReference="3" description="Input, element 3" causality="input" variability="continuous">
      <Real start="3"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y" valueReference="4" description="Sum of the elements" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1 2 3"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
