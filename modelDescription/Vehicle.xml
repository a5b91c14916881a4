<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-vehicle/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-vehicle -->
<fmiModelDescription fmiVersion="2.0" modelName="Vehicle" guid="{5252a6af-b3b7-7740-8cf3-fc2062cffde2}" description="Physical longitudinal model of a 4x2 tractor with semi-trailer (the reference truck): engine with full-load and motoring curves and torque lag, 12-speed AMT with automatic gear selection and traction interruption, launch clutch, service brakes, rolling resistance, air drag and grade; or (model = simplified) the time-varying linear model identified from it" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Vehicle" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%"><BaseUnit factor="0.01"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="rpm"><BaseUnit s="-1" rad="1" factor="0.10471975511965977"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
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
  <DefaultExperiment startTime="0.0" stopTime="600.0" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="accelerator_pedal" valueReference="1" description="Accelerator pedal position [%], 0 = released, 100 = floored; values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="brake_pedal" valueReference="2" description="Brake pedal position [%]; 100 % gives 5 m/s2 of service braking; values outside 0-100 are clamped (warned once)" causality="input" variability="continuous">
      <Real unit="%" min="0.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="road_grade" valueReference="3" description="Road grade as a fraction, rise over run (0.05 = 5 % uphill); outside -0.5...0.5 is refused (a percent given as a fraction?)" causality="input" variability="continuous">
      <Real unit="1" min="-0.5" max="0.5" start="0.0"/>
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
    <ScalarVariable name="gear" valueReference="13" description="Engaged gear: 0 = neutral (also while a shift&apos;s clutch is open), 1-12" causality="output" variability="discrete">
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
    <ScalarVariable name="mass" valueReference="101" description="Gross combination mass [kg]: ~15.7 t empty (VECTO generic Class 5) to 40 t (EU gross combination weight)" causality="parameter" variability="fixed">
      <Real unit="kg" min="15000.0" max="40000.0" start="40000.0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="final_drive" valueReference="102" description="Final drive (axle) ratio: 2.64 VECTO generic; 2.59-3.42 in European long haul" causality="parameter" variability="fixed">
      <Real unit="1" min="2.0" max="5.0" start="2.64"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="tyre_radius" valueReference="103" description="Dynamic tyre radius [m]: 0.492 VECTO generic (315/70 R22.5)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.4" max="0.6" start="0.492"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="drag_area" valueReference="104" description="Air drag area Cd*A [m2]: 5.3 VECTO generic (4.7-5.7)" causality="parameter" variability="fixed">
      <Real unit="m2" min="3.0" max="8.0" start="5.3"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="rolling_resistance" valueReference="105" description="Rolling resistance coefficient: 0.0055 typical (0.0047-0.0065, carculator/VECTO)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.002" max="0.015" start="0.0055"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="driveline_efficiency" valueReference="106" description="Driveline efficiency from engine to wheels (0.89-0.97, carculator/FASTSim)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.8" max="1.0" start="0.95"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="upshift_engine_speed" valueReference="107" description="Engine speed above which the gear selector shifts up [rpm] (thesis Alg. 1; Opticruise upshifts before ~1700 rpm)" causality="parameter" variability="fixed">
      <Real unit="rpm" min="1000.0" max="2300.0" start="1600.0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="downshift_engine_speed" valueReference="108" description="Engine speed below which the gear selector shifts down [rpm] (thesis Alg. 1); must stay below the upshift speed" causality="parameter" variability="fixed">
      <Real unit="rpm" min="600.0" max="1500.0" start="900.0"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="clutch_time" valueReference="109" description="Traction interruption of one shift [s] (VECTO generic AMT-12: ~0.5-1.0 s; thesis: clutch ~0.5 s)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.1" max="2.0" start="0.5"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="shift_lockout_time" valueReference="110" description="Time after a shift before the next may start [s] (thesis Alg. 2: 0.5-1 s; with the clutch time it gives the 2 s between shifts of VECTO&apos;s AMT)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="10.0" start="1.5"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="torque_time_constant" valueReference="111" description="First-order lag of the engine torque build-up [s] (VECTO generic engine: 0.11-0.58 s)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.05" max="2.0" start="0.25"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="internal_step" valueReference="112" description="Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="0.01" start="0.001"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="fault_neutral_start_time" valueReference="113" description="Fault injection: time at which the gearbox fails a shift and stays in neutral [s] (the failure the thesis met on its HIL simulator, Fig. 4.5)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="fault_neutral_duration" valueReference="114" description="Fault injection: how long the gearbox stays stuck in neutral [s]; 0 = no fault" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="idle_speed" valueReference="115" description="Engine idle speed [rpm]: 600 (Scania DC09, truck table)" causality="parameter" variability="fixed">
      <Real unit="rpm" min="500.0" max="800.0" start="600.0"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="launch_engine_speed" valueReference="116" description="Highest engine speed the launch clutch holds while slipping at full pedal [rpm] (start of the torque plateau)" causality="parameter" variability="fixed">
      <Real unit="rpm" min="700.0" max="1400.0" start="1000.0"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="start_gear" valueReference="117" description="Gear the truck pulls away in, also the lowest the selector uses (Opticruise default: 2nd)" causality="parameter" variability="fixed">
      <Integer min="1" max="6" start="2"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="max_brake_deceleration" valueReference="118" description="Service-brake deceleration at 100 % brake pedal [m/s2] (UN R13, N3 vehicles: at least 5)" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="1.0" max="10.0" start="5.0"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="air_density" valueReference="119" description="Air density [kg/m3] (ISO standard atmosphere 1.225)" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="0.9" max="1.5" start="1.225"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="model" valueReference="120" description="Vehicle model: reference (the physical truck) or simplified (the identified time-varying linear model of thesis 3.1.3, read from model_file; the truck parameters above do not apply to it, its model file carries its own)" causality="parameter" variability="fixed">
      <Enumeration declaredType="VehicleModel" start="1"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="model_file" valueReference="121" description="Model file (JSON) of the simplified vehicle: empty = resources/calibrated_model.json shipped in the FMU (identified by fmu-tools calibrate from the 9 L, 40 t truck); a path is read relative to the working directory. Read at fmi2ExitInitializationMode; a model of a longer sample time runs resampled to 10 ms steps" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="fault_stop_time" valueReference="122" description="Fault injection for a master&apos;s error handling: at this time [s] the FMU ends the run itself, as fault_stop_kind says; 0 = never" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="fault_stop_kind" valueReference="123" description="How the FMU ends the run at fault_stop_time: discard (fmi2Discard, terminated) or error (fmi2Error)" causality="parameter" variability="fixed">
      <Enumeration declaredType="StopFault" start="1"/>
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
