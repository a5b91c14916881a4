<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-deliveryvan/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-deliveryvan -->
<fmiModelDescription fmiVersion="2.0" modelName="DeliveryVan" guid="{45cbf9a3-dcec-a75c-d670-473fbc656681}" description="Test vehicle for calibrating a driver, with an interface of its own names and units: longitudinal model of a 3.5 t front-wheel-drive panel van like the Fiat Ducato 35 160 Multijet: 3.0 L, 115.5 kW, 400 Nm diesel (turbo lag, idle governor), six-speed automated manual gearbox with a traction interruption per shift and an automated launch clutch (no creep), traction control, hydraulic brakes with free travel, rolling resistance, air drag and slope" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DeliveryVan" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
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
    <Unit name="km/h">
      <BaseUnit m="1" s="-1" factor="0.2777777777777778"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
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
    <ScalarVariable name="throttle" valueReference="1" description="Throttle pedal as a fraction, 0 = released, 1 = floored (torque linear from engine braking to full load); values outside 0-1 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="1" min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="brake" valueReference="2" description="Brake pedal as a fraction, 0-1: the first 0.05 is free travel, 1 gives full_brake_deceleration_mps2; values outside 0-1 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="1" min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="slope_percent" valueReference="3" description="Road slope [%], rise over run x 100 (5 = 5 % uphill); outside -50...50 is refused" causality="input" variability="continuous">
      <Real unit="%" min="-50" max="50" start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="vehicle_speed_kmh" valueReference="10" description="Vehicle speed [km/h], never negative" causality="output" variability="continuous">
      <Real unit="km/h"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="longitudinal_accel_mps2" valueReference="11" description="Longitudinal acceleration [m/s2] over the last internal step" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="odometer_m" valueReference="12" description="Distance travelled since the start [m]" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="current_gear" valueReference="13" description="Gear, 1-6; 0 while a shift has the clutch open (no traction for shift_time_s)" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="engine_rpm" valueReference="14" description="Engine speed [rpm]; at least idle (800 rpm) but for a governor droop" causality="output" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="engine_torque_nm" valueReference="15" description="Engine torque at the crankshaft [N.m]; negative when the engine brakes" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="clutch_slipping" valueReference="16" description="True while the automated clutch slips or is open outside a shift: launching, or standing (the van does not creep)" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="payload_kg" valueReference="100" description="Load carried [kg], on top of curb_mass_kg: 1400 brings a Fiat Ducato 35 van to its 3.5 t gross vehicle weight" causality="parameter" variability="fixed">
      <Real unit="kg" min="0" max="1600" start="1400"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="curb_mass_kg" valueReference="101" description="Empty van with driver [kg]: 2100 (assumed: Ducato 35 vans weigh 1.9-2.2 t empty)" causality="parameter" variability="fixed">
      <Real unit="kg" min="1600" max="2600" start="2100"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="final_drive_ratio" valueReference="102" description="Final drive ratio: 4.222 (as published for the 2006 Ducato 3.0; 4.563 on the heavy chassis)" causality="parameter" variability="fixed">
      <Real unit="1" min="3" max="6" start="4.222"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="wheel_radius_m" valueReference="103" description="Dynamic wheel radius [m]: 0.335 (215/70 R15 C tyres, 0.682 m diameter)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.28" max="0.42" start="0.335"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="drag_coefficient" valueReference="104" description="Air drag coefficient Cd: 0.33 (assumed for a high-roof panel van); drag = 0.5 x 1.225 kg/m3 x Cd x frontal_area_m2 x v^2" causality="parameter" variability="fixed">
      <Real unit="1" min="0.2" max="0.8" start="0.33"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="frontal_area_m2" valueReference="105" description="Frontal area [m2]: 4.4 (assumed: 2.05 m wide, 2.5 m high, rounded corners)" causality="parameter" variability="fixed">
      <Real unit="m2" min="2.5" max="7" start="4.4"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="rolling_resistance_coefficient" valueReference="106" description="Rolling resistance coefficient: 0.0085 (assumed: EU tyre label class C-D for C2 van tyres)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.004" max="0.02" start="0.0085"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="drivetrain_efficiency" valueReference="107" description="Efficiency from engine to wheels, both ways: 0.92 (assumed: a transaxle with the differential)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.8" max="1" start="0.92"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="shift_time_s" valueReference="108" description="Traction interruption of one shift [s]: 0.7 (assumed; van AMTs of that generation were known for slow shifts)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.2" max="2" start="0.7"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="full_brake_deceleration_mps2" valueReference="109" description="Deceleration at brake = 1 [m/s2]: 6.43 (UN R13-H minimum for N1 vehicles)" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="4" max="10" start="6.43"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="solver_step_s" valueReference="110" description="Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it" causality="parameter" variability="fixed">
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
