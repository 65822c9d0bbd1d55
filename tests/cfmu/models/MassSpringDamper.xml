<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="MassSpringDamper" guid="{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c06}"
  description="Mass-spring-damper m x'' + c x' + k x = F (Model Exchange and Co-Simulation)"
  generationTool="dobsim tests/cfmu" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="MassSpringDamper" completedIntegratorStepNotNeeded="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <CoSimulation modelIdentifier="MassSpringDamper" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact" description="position">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous" initial="exact" description="velocity">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="1"/>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="2"/>
    </ScalarVariable>
    <ScalarVariable name="F" valueReference="5" causality="input" variability="continuous" description="applied force">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="6" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1" min="1e-9"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="7" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="8" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="4"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies="1 2 5"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies="1 2 5 6 7 8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
