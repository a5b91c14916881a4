<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-electrictruck/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-electrictruck -->
<fmiModelDescription fmiVersion="2.0" modelName="ElectricTruck" guid="{a2f4fdb1-3991-9561-f527-47ec7f24f5b5}" description="Test vehicle for calibrating a driver: longitudinal model of a 40 t battery-electric tractor with semi-trailer: one 350 kW, 3500 Nm central motor (constant torque, then constant power) on one fixed reduction, no gearbox, blended braking (the brake pedal asks for regenerative torque first, air brakes with a build-up lag for the rest), lift-off regeneration, brake override, a 90 km/h limiter, rolling resistance, air drag and grade" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ElectricTruck" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%">
      <BaseUnit factor="0.01"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kW">
      <BaseUnit kg="1" m="2" s="-3" factor="1000"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="km/h">
      <BaseUnit m="1" s="-1" factor="0.2777777777777778"/>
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
    <ScalarVariable name="accelerator_pedal" valueReference="1" description="Accelerator pedal position [%], 0 = released (lift-off regeneration coast_regen_torque), 100 = the motor's torque limit; ignored while brake_pedal is pressed; values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="brake_pedal" valueReference="2" description="Brake pedal position [%]; asks for brake_pedal x max_brake_deceleration on top of the lift-off regeneration: regenerative up to the motor's limit, friction (air brakes) for the rest; values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="road_grade" valueReference="3" description="Road grade as a fraction, rise over run (0.05 = 5 % uphill), -0.5 to 0.5" causality="input" variability="continuous">
      <Real unit="1" min="-0.5" max="0.5" start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="speed" valueReference="10" description="Vehicle speed [m/s], never negative" causality="output" variability="continuous">
      <Real unit="m/s"/>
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
    <ScalarVariable name="motor_speed" valueReference="14" description="Traction motor speed [rpm], proportional to the vehicle speed (one fixed reduction, drive_ratio)" causality="output" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="motor_torque" valueReference="16" description="Traction motor torque [N.m]; negative while regenerating" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="friction_brake_force" valueReference="17" description="Force of the friction brakes at the wheels [N]: what regeneration leaves of the brake_pedal's request" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="mass" valueReference="100" description="Gross combination mass [kg]: 40000 (EU gross combination weight)" causality="parameter" variability="fixed">
      <Real unit="kg" min="17000" max="44000" start="40000"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="drive_ratio" valueReference="101" description="Fixed reduction from motor to wheels: 6.5 (assumed: motor_max_speed reaches 100 km/h)" causality="parameter" variability="fixed">
      <Real unit="1" min="2" max="20" start="6.5"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="tyre_radius" valueReference="102" description="Dynamic tyre radius [m]: 0.492 (VECTO generic 315/70 R22.5)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.4" max="0.6" start="0.492"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="drag_area" valueReference="103" description="Air drag area Cd*A [m2]: 5.3 (VECTO generic tractor with semi-trailer)" causality="parameter" variability="fixed">
      <Real unit="m2" min="3" max="8" start="5.3"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="rolling_resistance" valueReference="104" description="Rolling resistance coefficient: 0.0055 (typical, carculator/VECTO)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.002" max="0.015" start="0.0055"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="air_density" valueReference="105" description="Air density [kg/m3] (ISO standard atmosphere 1.225)" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="1" max="1.4" start="1.225"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="driveline_efficiency" valueReference="106" description="Efficiency from motor to wheels, both ways: 0.95 (assumed: one reduction and the axle)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.8" max="1" start="0.95"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="motor_peak_torque" valueReference="107" description="Motor torque limit up to the base speed [N.m], driving and regenerating: 3500 (Dana TM4 SUMO HD)" causality="parameter" variability="fixed">
      <Real unit="N.m" min="500" max="10000" start="3500"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="motor_peak_power" valueReference="108" description="Motor power limit above the base speed [kW]: 350 (Dana TM4 SUMO HD); no thermal derating" causality="parameter" variability="fixed">
      <Real unit="kW" min="50" max="1000" start="350"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="motor_max_speed" valueReference="109" description="Motor maximum speed [rpm], the torque fading to 0 over its last 5 %: 3500 (assumed); must lie above the base speed motor_peak_power / motor_peak_torque" causality="parameter" variability="fixed">
      <Real unit="rpm" min="1000" max="20000" start="3500"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="motor_torque_time_constant" valueReference="110" description="First-order lag of the motor torque [s]: 0.1 (assumed: the inverter's torque ramp); 0 = none" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1" start="0.1"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="coast_regen_torque" valueReference="111" description="Regenerative motor torque at 0 % accelerator_pedal [N.m]: 350 (assumed, a tenth of the peak, about 0.12 m/s2 at 40 t); 0 = free coasting" causality="parameter" variability="fixed">
      <Real unit="N.m" min="0" max="10000" start="350"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="max_brake_deceleration" valueReference="112" description="Deceleration asked at 100 % brake_pedal [m/s2]: 5.0 (UN R13 type-0 test, N3 vehicles)" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="3" max="8" start="5"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="brake_time_constant" valueReference="113" description="First-order lag of the friction (air) brakes' force [s]: 0.3 (UN R13 Annex 6 allows 0.6 s to 75 %); 0 = none" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="speed_limit" valueReference="114" description="Speed limiter [km/h], the driving torque fading to 0 over the last 2 km/h: 90 (EU limit for N3 vehicles, Directive 92/6/EEC)" causality="parameter" variability="fixed">
      <Real unit="km/h" min="30" max="150" start="90"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="internal_step" valueReference="115" description="Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0002" max="0.01" start="0.002"/>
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
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
