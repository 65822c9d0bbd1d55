<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Feedthrough3" instantiationToken="{8e4c2a17-5b3d-4f6e-9a1c-7d2b0e5f3a68}"
  description="Every input copied to the output of the same type" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Feedthrough3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Colour">
      <Item name="red" value="1" description="Red"/>
      <Item name="green" value="2"/>
      <Item name="blue" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Instantiation and model events"/>
    <Category name="logStatusError" description="Refused calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="real_in" valueReference="1" causality="input" start="0" unit="m" min="-10" max="10" description="Float64 input"/>
    <Float32 name="f32_in" valueReference="2" causality="input" start="0" description="Float32 input"/>
    <Int32 name="int_in" valueReference="3" causality="input" variability="discrete" start="0" min="-100" max="100" description="Int32 input"/>
    <Boolean name="bool_in" valueReference="4" causality="input" variability="discrete" start="false" description="Boolean input"/>
    <Enumeration name="enum_in" valueReference="5" declaredType="Colour" causality="input" variability="discrete" start="1" description="Enumeration input"/>
    <Int32 name="arr_in" valueReference="6" causality="input" variability="discrete" start="1 2" description="Int32[2] input">
      <Dimension start="2"/>
    </Int32>
    <Float64 name="real_out" valueReference="11" causality="output" initial="calculated" unit="m" description="real_in"/>
    <Float32 name="f32_out" valueReference="12" causality="output" initial="calculated" description="f32_in"/>
    <Int32 name="int_out" valueReference="13" causality="output" variability="discrete" initial="calculated" description="int_in"/>
    <Boolean name="bool_out" valueReference="14" causality="output" variability="discrete" initial="calculated" description="bool_in"/>
    <Enumeration name="enum_out" valueReference="15" declaredType="Colour" causality="output" variability="discrete" initial="calculated" description="enum_in"/>
    <Int32 name="arr_out" valueReference="16" causality="output" variability="discrete" initial="calculated" description="arr_in">
      <Dimension start="2"/>
    </Int32>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="11" dependencies="1"/>
    <Output valueReference="12" dependencies="2"/>
    <Output valueReference="13" dependencies="3"/>
    <Output valueReference="14" dependencies="4"/>
    <Output valueReference="15" dependencies="5"/>
    <Output valueReference="16" dependencies="6"/>
    <InitialUnknown valueReference="11" dependencies="1"/>
    <InitialUnknown valueReference="12" dependencies="2"/>
    <InitialUnknown valueReference="13" dependencies="3"/>
    <InitialUnknown valueReference="14" dependencies="4"/>
    <InitialUnknown valueReference="15" dependencies="5"/>
    <InitialUnknown valueReference="16" dependencies="6"/>
  </ModelStructure>
</fmiModelDescription>
