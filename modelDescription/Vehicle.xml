<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-vehicle/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-vehicle -->
<fmiModelDescription fmiVersion="2.0" modelName="Vehicle" guid="{76a729d2-7ab2-eab7-f504-16bb59965050}" description="Reference truck: longitudinal physics of a 4x2 tractor with semi-trailer (9 L or 16 L engine, 12-speed AMT, 15-40 t), or (model = simplified) the linear model identified from it" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Vehicle" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%">
      <BaseUnit factor="0.01"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Engine" description="Engine of the reference truck">
      <Enumeration>
        <Item name="dc09" value="1" description="9 L, 320 hp (239 kW) at 1900 rpm, 1600 Nm at 1050-1300 rpm, like the Scania DC09"/>
        <Item name="dc16" value="2" description="16 L V8, 730 hp (537 kW) at 1900 rpm, 3500 Nm at 1000-1400 rpm, like the Scania DC16"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="VehicleModel" description="Vehicle model that runs">
      <Enumeration>
        <Item name="reference" value="1" description="The physical reference truck (engine map, AMT, launch clutch, road load)"/>
        <Item name="simplified" value="2" description="The simplified vehicle identified from the reference truck (thesis 3.1.3), from model_file"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="StopFault" description="How the vehicle ends the run itself at fault_stop_time">
      <Enumeration>
        <Item name="discard" value="1" description="fmi2Discard with the terminated status: the FMU ends the simulation"/>
        <Item name="error" value="2" description="fmi2Error: the model failed"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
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
    <ScalarVariable name="accelerator_pedal" valueReference="1" description="Accelerator pedal position [%], 0 = released, 100 = floored (clamped into range, warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="brake_pedal" valueReference="2" description="Brake pedal position [%], 0-100; 100 % gives max_brake_deceleration (clamped into range, warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="road_grade" valueReference="3" description="Road grade as a fraction, rise over run (0.05 = 5 % uphill), -0.5 to 0.5" causality="input" variability="continuous">
      <Real unit="1" min="-0.5" max="0.5" start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="speed" valueReference="10" description="Vehicle speed [m/s], never negative" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="acceleration" valueReference="11" description="Longitudinal acceleration [m/s2] over the last internal step" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="distance" valueReference="12" description="Distance travelled since the start [m]" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="gear" valueReference="13" description="Engaged gear: 0 = neutral (also while a shift's clutch is open), 1-12" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="engine_speed" valueReference="14" description="Engine speed [rpm], never below idle" causality="output" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="shift_in_progress" valueReference="15" description="True while the clutch is open for a shift (or the gearbox is stuck in neutral): no traction" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="engine_torque" valueReference="16" description="Engine torque [N.m]; negative when the engine brakes (motoring)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="engine" valueReference="100" description="Engine: dc09 (9 L, 320 hp, 1600 Nm) or dc16 (16 L, 730 hp, 3500 Nm)" causality="parameter" variability="fixed">
      <Enumeration declaredType="Engine" start="1"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="mass" valueReference="101" description="Gross combination mass [kg], 15 t (empty) to 40 t" causality="parameter" variability="fixed">
      <Real unit="kg" min="15000" max="40000" start="40000"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="final_drive" valueReference="102" description="Final drive (axle) ratio" causality="parameter" variability="fixed">
      <Real unit="1" min="2" max="5" start="2.64"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="tyre_radius" valueReference="103" description="Dynamic tyre radius [m]" causality="parameter" variability="fixed">
      <Real unit="m" min="0.4" max="0.6" start="0.492"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="drag_area" valueReference="104" description="Air drag area Cd x A [m2]" causality="parameter" variability="fixed">
      <Real unit="m2" min="3" max="8" start="5.3"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="rolling_resistance" valueReference="105" description="Rolling resistance coefficient" causality="parameter" variability="fixed">
      <Real unit="1" min="0.002" max="0.015" start="0.0055"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="driveline_efficiency" valueReference="106" description="Driveline efficiency from engine to wheels" causality="parameter" variability="fixed">
      <Real unit="1" min="0.8" max="1" start="0.95"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="upshift_engine_speed" valueReference="107" description="Engine speed above which the gear selector shifts up [rpm]" causality="parameter" variability="fixed">
      <Real unit="rpm" min="1000" max="2300" start="1600"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="downshift_engine_speed" valueReference="108" description="Engine speed below which the gear selector shifts down [rpm], below upshift_engine_speed" causality="parameter" variability="fixed">
      <Real unit="rpm" min="600" max="1500" start="900"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="clutch_time" valueReference="109" description="Traction interruption of one shift [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.1" max="2" start="0.5"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="shift_lockout_time" valueReference="110" description="Time after a shift before the next may start [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="10" start="1.5"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="torque_time_constant" valueReference="111" description="Time constant of the engine torque build-up (first-order lag) [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0.05" max="2" start="0.25"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="internal_step" valueReference="112" description="Fixed internal step of the physics [s]; any communication step works" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="0.01" start="0.001"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="fault_neutral_start_time" valueReference="113" description="Fault injection: time at which the gearbox fails a shift and stays in neutral [s]" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="10000000" start="0"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="fault_neutral_duration" valueReference="114" description="Fault injection: how long the gearbox stays stuck in neutral [s]; 0 = no fault" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="10000000" start="0"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="idle_speed" valueReference="115" description="Engine idle speed [rpm]" causality="parameter" variability="fixed">
      <Real unit="rpm" min="500" max="800" start="600"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="launch_engine_speed" valueReference="116" description="Highest engine speed the launch clutch holds while slipping at full pedal [rpm]" causality="parameter" variability="fixed">
      <Real unit="rpm" min="700" max="1400" start="1000"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="start_gear" valueReference="117" description="Gear the truck pulls away in, also the lowest the selector uses" causality="parameter" variability="fixed">
      <Integer min="1" max="6" start="2"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="max_brake_deceleration" valueReference="118" description="Service-brake deceleration at 100 % brake pedal [m/s2]" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="1" max="10" start="5"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="air_density" valueReference="119" description="Air density [kg/m3]" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="0.9" max="1.5" start="1.225"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="model" valueReference="120" description="Vehicle model: reference (the physical truck) or simplified (the identified linear model of model_file)" causality="parameter" variability="fixed">
      <Enumeration declaredType="VehicleModel" start="1"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="model_file" valueReference="121" description="Model file (JSON) of the simplified vehicle; empty = the one shipped in resources/ (calibrated from the 9 L, 40 t truck), run at 10 ms steps" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="fault_stop_time" valueReference="122" description="Fault injection: time at which the FMU ends the run itself, as fault_stop_kind says [s]; 0 = never" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1000000000" start="0"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="fault_stop_kind" valueReference="123" description="How the FMU ends the run at fault_stop_time: discard (fmi2Discard, terminated) or error (fmi2Error)" causality="parameter" variability="fixed">
      <Enumeration declaredType="StopFault" start="1"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="engine_item" valueReference="1100" description="engine as an Integer, for masters without enumerations (libcosim, Ecos): 1 = dc09, 2 = dc16" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="model_item" valueReference="1120" description="model as an Integer, for masters without enumerations (libcosim, Ecos): 1 = reference, 2 = simplified" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="fault_stop_kind_item" valueReference="1123" description="fault_stop_kind as an Integer, for masters without enumerations (libcosim, Ecos): 1 = discard, 2 = error" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
