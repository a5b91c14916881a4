<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-cyclesource/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-cyclesource -->
<fmiModelDescription fmiVersion="2.0" modelName="CycleSource" guid="{184e5bd6-53c1-05f4-f919-29bf992e13fa}" description="Drive cycle source: the desired speed, its preview and the road grade of a cycle CSV in resources/, for masters without signal sources" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="CycleSource" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events: gear shifts, faults, clamped inputs"/>
    <Category name="logStatusWarning" description="Messages with status fmi2Warning"/>
    <Category name="logStatusError" description="Messages with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages with status fmi2Fatal"/>
    <Category name="logAll" description="All messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="600" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="desired_speed" valueReference="10" description="Desired speed of the cycle now [m/s], interpolated linearly, held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="desired_speed_ahead_1" valueReference="11" description="Desired speed 1 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="desired_speed_ahead_2" valueReference="12" description="Desired speed 2 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="desired_speed_ahead_3" valueReference="13" description="Desired speed 3 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="desired_speed_ahead_4" valueReference="14" description="Desired speed 4 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="desired_speed_ahead_5" valueReference="15" description="Desired speed 5 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="desired_speed_ahead_6" valueReference="16" description="Desired speed 6 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="desired_speed_ahead_7" valueReference="17" description="Desired speed 7 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="desired_speed_ahead_8" valueReference="18" description="Desired speed 8 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="desired_speed_ahead_9" valueReference="19" description="Desired speed 9 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="desired_speed_ahead_10" valueReference="20" description="Desired speed 10 x preview_step ahead [m/s], held after the cycle's end" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="road_grade" valueReference="30" description="Road grade of the cycle now, a fraction (0.05 = 5 % uphill)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="cycle_file" valueReference="100" description="Cycle CSV (time_s, speed_mps, grade): a name under resources/, or an absolute path" causality="parameter" variability="fixed">
      <String start="cycle.csv"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="preview_step" valueReference="101" description="Spacing of the preview outputs desired_speed_ahead_k [s]; set it to the driver's preview_step" causality="parameter" variability="fixed">
      <Real unit="s" min="0.05" max="2" start="0.5"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="output_step" valueReference="102" description="Time between output updates [s]; the communication step should be a multiple of it" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="1" start="0.01"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
