<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="StairME" guid="{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c04}"
  description="Counter stepped up by time events every second (Model Exchange only, no states)"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="StairME" completedIntegratorStepNotNeeded="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.3"/>
  <ModelVariables>
    <ScalarVariable name="counter" valueReference="1" causality="output" variability="discrete" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="last_event" valueReference="2" causality="output" variability="discrete" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
