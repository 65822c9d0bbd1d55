<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Numbers3" instantiationToken="{c6e1f0a2-93b4-4d5e-8f7a-2b1c0d9e4f36}"
  description="Every FMI 3.0 numeric type, Int64 and UInt64 included, each output a copy of its input" generationTool="dobsim tests/cfmu"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Numbers3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <TypeDefinitions>
    <EnumerationType name="Colour">
      <Item name="red" value="1"/>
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
    <Float32 name="f32_in" valueReference="1" causality="input" variability="continuous" start="0.5" description="Float32 input"/>
    <Float32 name="f32_out" valueReference="101" causality="output" variability="continuous" description="Float32 output = f32_in"/>
    <Float64 name="f64_in" valueReference="2" causality="input" variability="continuous" start="1.5" description="Float64 input"/>
    <Float64 name="f64_out" valueReference="102" causality="output" variability="continuous" description="Float64 output = f64_in">
      <Alias name="f64_alias" description="Another name of f64_out"/>
    </Float64>
    <Int8 name="i8_in" valueReference="3" causality="input" variability="discrete" start="-8" description="Int8 input"/>
    <Int8 name="i8_out" valueReference="103" causality="output" variability="discrete" description="Int8 output = i8_in"/>
    <UInt8 name="u8_in" valueReference="4" causality="input" variability="discrete" start="200" description="UInt8 input"/>
    <UInt8 name="u8_out" valueReference="104" causality="output" variability="discrete" description="UInt8 output = u8_in"/>
    <Int16 name="i16_in" valueReference="5" causality="input" variability="discrete" start="-16000" description="Int16 input"/>
    <Int16 name="i16_out" valueReference="105" causality="output" variability="discrete" description="Int16 output = i16_in"/>
    <UInt16 name="u16_in" valueReference="6" causality="input" variability="discrete" start="60000" description="UInt16 input"/>
    <UInt16 name="u16_out" valueReference="106" causality="output" variability="discrete" description="UInt16 output = u16_in"/>
    <Int32 name="i32_in" valueReference="7" causality="input" variability="discrete" start="-2000000000" description="Int32 input"/>
    <Int32 name="i32_out" valueReference="107" causality="output" variability="discrete" description="Int32 output = i32_in"/>
    <UInt32 name="u32_in" valueReference="8" causality="input" variability="discrete" start="4000000000" description="UInt32 input"/>
    <UInt32 name="u32_out" valueReference="108" causality="output" variability="discrete" description="UInt32 output = u32_in"/>
    <Int64 name="i64_in" valueReference="9" causality="input" variability="discrete" start="9007199254740993" description="Int64 input"/>
    <Int64 name="i64_out" valueReference="109" causality="output" variability="discrete" description="Int64 output = i64_in"/>
    <UInt64 name="u64_in" valueReference="10" causality="input" variability="discrete" start="18000000000000000000" description="UInt64 input"/>
    <UInt64 name="u64_out" valueReference="110" causality="output" variability="discrete" description="UInt64 output = u64_in"/>
    <Boolean name="bool_in" valueReference="11" causality="input" variability="discrete" start="true" description="Boolean input"/>
    <Boolean name="bool_out" valueReference="111" causality="output" variability="discrete" description="Boolean output = bool_in"/>
    <Enumeration name="enum_in" valueReference="14" causality="input" variability="discrete" declaredType="Colour" start="2" description="Enumeration input"/>
    <Enumeration name="enum_out" valueReference="114" causality="output" variability="discrete" declaredType="Colour" description="Enumeration output = enum_in"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="101" dependencies="1"/>
    <Output valueReference="102" dependencies="2"/>
    <Output valueReference="103" dependencies="3"/>
    <Output valueReference="104" dependencies="4"/>
    <Output valueReference="105" dependencies="5"/>
    <Output valueReference="106" dependencies="6"/>
    <Output valueReference="107" dependencies="7"/>
    <Output valueReference="108" dependencies="8"/>
    <Output valueReference="109" dependencies="9"/>
    <Output valueReference="110" dependencies="10"/>
    <Output valueReference="111" dependencies="11"/>
    <Output valueReference="114" dependencies="14"/>
    <InitialUnknown valueReference="101" dependencies="1"/>
    <InitialUnknown valueReference="102" dependencies="2"/>
    <InitialUnknown valueReference="103" dependencies="3"/>
    <InitialUnknown valueReference="104" dependencies="4"/>
    <InitialUnknown valueReference="105" dependencies="5"/>
    <InitialUnknown valueReference="106" dependencies="6"/>
    <InitialUnknown valueReference="107" dependencies="7"/>
    <InitialUnknown valueReference="108" dependencies="8"/>
    <InitialUnknown valueReference="109" dependencies="9"/>
    <InitialUnknown valueReference="110" dependencies="10"/>
    <InitialUnknown valueReference="111" dependencies="11"/>
    <InitialUnknown valueReference="114" dependencies="14"/>
  </ModelStructure>
</fmiModelDescription>
