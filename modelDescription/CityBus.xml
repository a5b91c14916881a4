<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-citybus/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-citybus -->
<fmiModelDescription fmiVersion="2.0" modelName="CityBus" guid="{22c43e9f-d997-bfcb-6aff-c636303fe9c3}" description="Test vehicle for calibrating a driver: longitudinal model of an 18 t solo city bus like the Mercedes-Benz Citaro with a 7.7 L, 220 kW, 1200 Nm diesel (turbo lag, idle governor), a six-speed automatic with a hydrodynamic torque converter (torque multiplication up to 1.8, creep, lock-up from 2nd gear), load-dependent powershifts without traction interruption, air brakes with a build-up lag, rolling resistance, air drag and grade" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="CityBus" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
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
    <ScalarVariable name="accelerator_pedal" valueReference="1" description="Accelerator pedal position [%], 0 = released, 100 = floored (torque linear from engine braking to full load); values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="brake_pedal" valueReference="2" description="Brake pedal position [%]; 100 % asks for max_brake_deceleration of service braking, built up through the air brake's lag brake_time_constant; values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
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
    <ScalarVariable name="gear" valueReference="13" description="Engaged gear, 1-6 (drive is always engaged: at rest the bus creeps in 1st unless braked); a powershift keeps traction and shows the old gear until it ends" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="engine_speed" valueReference="14" description="Engine speed [rpm]; with the converter open it runs above the gearbox input (converter slip)" causality="output" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="shift_in_progress" valueReference="15" description="True while a powershift runs (the ratio moves from the old gear's to the new one's over shift_time, with traction)" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="engine_torque" valueReference="16" description="Engine torque at the crankshaft [N.m]; negative when the engine brakes" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="converter_locked" valueReference="17" description="True while the torque converter's lock-up clutch is closed (2nd-6th gear above a turbine speed of about 900 rpm): engine speed follows the wheels" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="mass" valueReference="100" description="Vehicle mass [kg]: 18000 = the Mercedes-Benz Citaro's permissible gross vehicle weight; about 11 t empty" causality="parameter" variability="fixed">
      <Real unit="kg" min="10000" max="20000" start="18000"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="final_drive" valueReference="101" description="Rear axle ratio: 5.77 (Euro VI Citaro with the OM 936 h)" causality="parameter" variability="fixed">
      <Real unit="1" min="4" max="7.5" start="5.77"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="tyre_radius" valueReference="102" description="Dynamic tyre radius [m]: 0.465 (VECTO's automatic-transmission bus test; 275/70 R22.5)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.4" max="0.55" start="0.465"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="drag_area" valueReference="103" description="Air drag area Cd*A [m2]: 4.8 = Cd 0.65 (assumed) x 7.4 m2 frontal area (2.55 m x 2.9 m)" causality="parameter" variability="fixed">
      <Real unit="m2" min="2" max="10" start="4.8"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="rolling_resistance" valueReference="104" description="Rolling resistance coefficient: 0.007 (assumed: EU tyre label class D for C3 tyres)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.003" max="0.015" start="0.007"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="air_density" valueReference="105" description="Air density [kg/m3] (ISO standard atmosphere 1.225)" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="1" max="1.4" start="1.225"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="driveline_efficiency" valueReference="106" description="Efficiency from the converter's turbine to the wheels: 0.92 (assumed: planetary gearbox 0.96 x axle 0.96)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.8" max="1" start="0.92"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="max_brake_deceleration" valueReference="107" description="Service-brake deceleration at 100 % brake_pedal [m/s2]: 5.0 (UN R13 type-0 test, M3 vehicles)" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="3" max="8" start="5"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="brake_time_constant" valueReference="108" description="First-order lag of the air brakes' force [s]: 0.3 (75 % in 0.4 s; UN R13 Annex 6 allows 0.6 s); 0 = none" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="shift_time" valueReference="109" description="Duration of one powershift [s]: 0.8 (VECTO's default powershift time)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.2" max="2" start="0.8"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="internal_step" valueReference="110" description="Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0002" max="0.005" start="0.001"/>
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
      <Unknown index="11"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
