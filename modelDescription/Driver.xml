<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the variable table in fmu-driver/src; do not edit. Rewrite it with: UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-driver -->
<fmiModelDescription fmiVersion="2.0" modelName="Driver" guid="{b1072204-288f-49b9-77e2-e790da50797e}" description="Human-like longitudinal driver: presses the accelerator and brake pedals to follow a desired speed as a human would" author="fmu-driver-truck project" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi-slave 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Driver" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="%">
      <BaseUnit factor="0.01"/>
    </Unit>
    <Unit name="%/(m/s)">
      <BaseUnit m="-1" s="1" factor="0.01"/>
    </Unit>
    <Unit name="%/(m/s2)">
      <BaseUnit m="-1" s="2" factor="0.01"/>
    </Unit>
    <Unit name="%/m">
      <BaseUnit m="-1" factor="0.01"/>
    </Unit>
    <Unit name="%/s">
      <BaseUnit s="-1" factor="0.01"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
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
    <Unit name="s/m2">
      <BaseUnit m="-2" s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Controller" description="Driver controller">
      <Enumeration>
        <Item name="pid" value="1" description="PID driver: gas and brake PIDs, pedal filter, pedal lock, gear stimuli"/>
        <Item name="pi_ff" value="2" description="PI plus feed-forward through an inverse vehicle model; human_limits off: the internal driver"/>
        <Item name="mpc" value="3" description="Model predictive control on the identified vehicle model (model_file) with a Kalman observer"/>
        <Item name="hold" value="4" description="Open loop: holds the pedals at hold_accelerator and hold_brake, one at a time; for tests"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ActivePedal" description="Where the driver's right foot is">
      <Enumeration>
        <Item name="none" value="0" description="At rest, before the first press"/>
        <Item name="accelerator" value="1" description="On the accelerator (it may be at 0 %)"/>
        <Item name="brake" value="2" description="On the brake (it may be at 0 %)"/>
        <Item name="moving" value="3" description="Moving between the pedals: both at 0 %"/>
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
  <DefaultExperiment startTime="0" stopTime="600" stepSize="0.02"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="desired_speed" valueReference="1" description="Desired speed now, 0 to 100 m/s; a value outside is clamped (warned once)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="desired_speed_ahead_1" valueReference="2" description="Desired speed 1 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="desired_speed_ahead_2" valueReference="3" description="Desired speed 2 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="desired_speed_ahead_3" valueReference="4" description="Desired speed 3 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="desired_speed_ahead_4" valueReference="5" description="Desired speed 4 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="desired_speed_ahead_5" valueReference="6" description="Desired speed 5 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="desired_speed_ahead_6" valueReference="7" description="Desired speed 6 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="desired_speed_ahead_7" valueReference="8" description="Desired speed 7 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="desired_speed_ahead_8" valueReference="9" description="Desired speed 8 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="desired_speed_ahead_9" valueReference="10" description="Desired speed 9 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="desired_speed_ahead_10" valueReference="11" description="Desired speed 10 x preview_step ahead, -1 to 100 m/s; negative = not given (the point before holds)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-1" max="100" start="-1"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="speed" valueReference="20" description="Measured vehicle speed, -2 to 100 m/s (a little below 0 at a roll-back); a value outside is clamped (warned once)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" min="-2" max="100" start="0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="gear" valueReference="21" description="Engaged gear, 0 to 18, 0 = neutral; clamped (warned once), so a reverse gear counts as neutral" causality="input" variability="discrete">
      <Integer min="0" max="18" start="0"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="engine_speed" valueReference="22" description="Engine speed, 0 to 10000 rpm, to estimate the total ratio; a value outside is clamped (warned once)" causality="input" variability="continuous">
      <Real unit="rpm" min="0" max="10000" start="0"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="accelerator_pedal" valueReference="30" description="Accelerator pedal position, 0 to 100 %; 0 while the brake is above 0" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="brake_pedal" valueReference="31" description="Brake pedal position, 0 to 100 %; 0 while the accelerator is above 0" causality="output" variability="continuous">
      <Real unit="%"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="active_pedal" valueReference="32" description="Which pedal the foot is on, or moving between them" causality="output" variability="discrete">
      <Enumeration declaredType="ActivePedal"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="controller" valueReference="100" description="Which controller drives: pid, pi_ff, mpc or hold (items of the Controller type)" causality="parameter" variability="fixed">
      <Enumeration declaredType="Controller" start="1"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="sample_time" valueReference="101" description="Driver's own sample time, 0.001 to 1 s; the pedals hold between samples" causality="parameter" variability="fixed">
      <Real unit="s" min="0.001" max="1" start="0.02"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="preview_step" valueReference="102" description="Spacing of the preview inputs desired_speed_ahead_k, 0.05 to 2 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0.05" max="2" start="0.5"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="reference_lead" valueReference="103" description="How far ahead of now the driver takes the desired speed it aims at, 0 to 10 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="10" start="0.5"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="gas_gain_scheduling" valueReference="104" description="PID: scale the gas PID by gas_reference_total_ratio / the current total ratio" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="gas_reference_total_ratio" valueReference="105" description="PID: total ratio (gear x final drive) at which the gas gains apply unscaled, 1 to 200" causality="parameter" variability="fixed">
      <Real unit="1" min="1" max="200" start="2.64"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="gas_kp" valueReference="106" description="PID: gas proportional gain at the reference ratio, 0 to 5000 %/(m/s)" causality="parameter" variability="fixed">
      <Real unit="%/(m/s)" min="0" max="5000" start="500"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="gas_ki" valueReference="107" description="PID: gas integral gain at the reference ratio, 0 to 5000 %/m" causality="parameter" variability="fixed">
      <Real unit="%/m" min="0" max="5000" start="40"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="gas_kd" valueReference="108" description="PID: gas derivative gain on the measured speed at the reference ratio, 0 to 5000 %/(m/s2)" causality="parameter" variability="fixed">
      <Real unit="%/(m/s2)" min="0" max="5000" start="100"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="brake_kp" valueReference="109" description="PID: brake proportional gain, 0 to 5000 %/(m/s)" causality="parameter" variability="fixed">
      <Real unit="%/(m/s)" min="0" max="5000" start="20"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="brake_ki" valueReference="110" description="PID: brake integral gain, 0 to 5000 %/m" causality="parameter" variability="fixed">
      <Real unit="%/m" min="0" max="5000" start="2"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="brake_kd" valueReference="111" description="PID: brake derivative gain on the measured speed, 0 to 5000 %/(m/s2)" causality="parameter" variability="fixed">
      <Real unit="%/(m/s2)" min="0" max="5000" start="2"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="integration_band" valueReference="112" description="The integrators (PIDs, PI) move only while the speed error is below this, 0.01 to 100 m/s" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.01" max="100" start="1"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="pedal_filter_time_constant" valueReference="113" description="PID: the pedal filter's low-pass time constant, 0 to 5 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="5" start="0.15"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="pedal_filter_max_step" valueReference="114" description="PID: the pedal filter's largest change per driver sample, 0.01 to 100 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0.01" max="100" start="3"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="lock_threshold" valueReference="115" description="PID: a pedal counts as in use above this position, 0 to 50 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="50" start="7"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="foot_transfer_time" valueReference="116" description="Time to move the foot from one pedal to the other, 0 to 5 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="5" start="0.4"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="pedal_press_rate" valueReference="117" description="Fastest pressing of either pedal, 1 to 10000 %/s" causality="parameter" variability="fixed">
      <Real unit="%/s" min="1" max="10000" start="100"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="pedal_release_rate" valueReference="118" description="Fastest releasing of either pedal, 1 to 10000 %/s" causality="parameter" variability="fixed">
      <Real unit="%/s" min="1" max="10000" start="200"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="reaction_time" valueReference="119" description="Reaction time on everything the driver perceives, 0 to 1 s; rounded up to whole samples" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1" start="0.16"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="neutral_stuck_time" valueReference="120" description="Time in neutral with the gas pressed that counts as a stuck gearbox, 0.1 to 60 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0.1" max="60" start="2"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="neutral_retry_wait" valueReference="121" description="Once stuck: how long the gas stays at 0 after a gear is engaged again, 0 to 600 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="600" start="1"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="human_limits" valueReference="122" description="PI + feed-forward: apply the human limits (reaction time, pedal rates, foot transfer)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="pi_kp" valueReference="123" description="PI + feed-forward: proportional gain, 0 to 100 1/s" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="100" start="1"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="pi_ki" valueReference="124" description="PI + feed-forward: integral gain, 0 to 100 1/s2" causality="parameter" variability="fixed">
      <Real unit="1/s2" min="0" max="100" start="0.2"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="ff_acceleration_window" valueReference="125" description="Feed-forward: the desired acceleration is the preview's slope over this window, 0.01 to 10 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0.01" max="10" start="2"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="ff_mass" valueReference="126" description="Feed-forward: vehicle mass, 1000 to 100000 kg" causality="parameter" variability="fixed">
      <Real unit="kg" min="1000" max="100000" start="40000"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="ff_drag_area" valueReference="127" description="Feed-forward: drag area Cd x A, 0 to 20 m2" causality="parameter" variability="fixed">
      <Real unit="m2" min="0" max="20" start="5.3"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="ff_rolling_resistance" valueReference="128" description="Feed-forward: rolling resistance coefficient, 0 to 0.05" causality="parameter" variability="fixed">
      <Real unit="1" min="0" max="0.05" start="0.0055"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="ff_air_density" valueReference="129" description="Feed-forward: air density, 0.5 to 1.5 kg/m3" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="0.5" max="1.5" start="1.2"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="ff_driveline_efficiency" valueReference="130" description="Feed-forward: driveline efficiency, 0.5 to 1" causality="parameter" variability="fixed">
      <Real unit="1" min="0.5" max="1" start="0.93"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="ff_engine_max_torque" valueReference="131" description="Feed-forward: engine full-load torque plateau, 1 to 20000 N.m" causality="parameter" variability="fixed">
      <Real unit="N.m" min="1" max="20000" start="1600"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="ff_engine_max_power" valueReference="132" description="Feed-forward: engine rated power, 1 to 2000 kW" causality="parameter" variability="fixed">
      <Real unit="kW" min="1" max="2000" start="239"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="ff_engine_motoring_torque" valueReference="133" description="Feed-forward: engine torque at 0 % accelerator (engine braking), -2000 to 0 N.m" causality="parameter" variability="fixed">
      <Real unit="N.m" min="-2000" max="0" start="-120"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="tyre_radius" valueReference="134" description="Dynamic tyre radius, to estimate the total ratio from engine speed and speed, 0.2 to 1.5 m" causality="parameter" variability="fixed">
      <Real unit="m" min="0.2" max="1.5" start="0.492"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="start_total_ratio" valueReference="135" description="Total ratio (gear x final drive) assumed below 1 m/s, 1 to 200" causality="parameter" variability="fixed">
      <Real unit="1" min="1" max="200" start="24.13"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="ff_full_brake_deceleration" valueReference="136" description="Feed-forward: deceleration at 100 % brake pedal, 0.5 to 15 m/s2" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0.5" max="15" start="5"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="model_file" valueReference="137" description="Model file (JSON) for controller = mpc; empty = that of resources/calibration.json, else resources/simplified_model.json" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="mpc_horizon" valueReference="138" description="MPC: prediction horizon, 0.5 to 10 s; reaction_time + mpc_horizon + mpc_lead within the preview" causality="parameter" variability="fixed">
      <Real unit="s" min="0.5" max="10" start="4"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="mpc_control_moves" valueReference="139" description="MPC: pedal moves over the horizon, 1 to 30; at most mpc_horizon / sample_time" causality="parameter" variability="fixed">
      <Integer min="1" max="30" start="8"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="mpc_shift_forecast" valueReference="140" description="MPC: forecast the gear shifts over the horizon with the model file's gear selector" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="mpc_speed_weight" valueReference="141" description="MPC: weight on the squared speed error, 0 to 1000 s/m2" causality="parameter" variability="fixed">
      <Real unit="s/m2" min="0" max="1000" start="40"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="mpc_gas_weight" valueReference="142" description="MPC: weight on the squared accelerator position, 0 to 1000 1/s" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="0.01"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="mpc_brake_weight" valueReference="143" description="MPC: weight on the squared brake position, 0 to 1000 1/s" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0" max="1000" start="0.05"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="mpc_pedal_change_weight" valueReference="144" description="MPC: weight on the squared pedal change between moves, 0 to 1000" causality="parameter" variability="fixed">
      <Real unit="1" min="0" max="1000" start="2"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="mpc_switch_margin" valueReference="145" description="MPC: how much cheaper the other pedal's program must be to switch pedals, 0 to 100" causality="parameter" variability="fixed">
      <Real unit="1" min="0" max="100" start="0.02"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="mpc_speed_noise" valueReference="146" description="MPC observer: standard deviation of the measured speed's error, 0.001 to 10 m/s" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.001" max="10" start="0.05"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="mpc_input_noise" valueReference="147" description="MPC observer: standard deviation of the model's error per model sample, as brake, 0 to 100 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="1"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="mpc_disturbance_noise" valueReference="148" description="MPC observer: drift of the disturbance (as brake) per square-root second, 0 to 1000 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="1000" start="3"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="mpc_gain_noise" valueReference="149" description="MPC observer: relative drift of the gas gain per square-root second, 0 to 10" causality="parameter" variability="fixed">
      <Real unit="1" min="0" max="10" start="0.05"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="mpc_max_iterations" valueReference="150" description="MPC: Clarabel's iteration limit per quadratic program, 1 to 1000; unsolved, the PID law drives" causality="parameter" variability="fixed">
      <Integer min="1" max="1000" start="50"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="mpc_lead" valueReference="151" description="MPC: how far ahead of each predicted instant it reads the desired speed, 0 to 1 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="1" start="0.1"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="mpc_error_decay" valueReference="152" description="MPC: the speed error's weight falls along the horizon as exp(-t / this), 0.1 to 100 s" causality="parameter" variability="fixed">
      <Real unit="s" min="0.1" max="100" start="1"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="derivative_filter_time_constant" valueReference="153" description="PID: the low-pass time constant on both PIDs' derivative of the measured speed, 0 to 5 s; 0 = unfiltered" causality="parameter" variability="fixed">
      <Real unit="s" min="0" max="5" start="0.05"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="comfort_shaping" valueReference="154" description="Follow steps of the desired speed at the comfort limits, seen no earlier than the lead + 1 s" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="comfort_acceleration" valueReference="155" description="Comfort acceleration up to 25 km/h (less above, as VECTO's driver), 0.1 to 5 m/s2" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0.1" max="5" start="1"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="comfort_deceleration" valueReference="156" description="Comfort deceleration up to 50 km/h (less above, as VECTO's driver), 0.1 to 8 m/s2" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0.1" max="8" start="1"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="ramp_follow_limit" valueReference="157" description="Desired-speed ramps up to this steep are followed as given, steeper ones at the comfort limits, 0 to 20 m/s2" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0" max="20" start="3"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="hold_accelerator" valueReference="160" description="controller = hold: accelerator pedal position held, 0 to 100 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="hold_brake" valueReference="161" description="controller = hold: brake pedal position held, 0 to 100 %" causality="parameter" variability="fixed">
      <Real unit="%" min="0" max="100" start="0"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="controller_item" valueReference="1100" description="controller as an Integer, for masters without enumerations (libcosim, Ecos): 1 = pid, 2 = pi_ff, 3 = mpc, 4 = hold" causality="parameter" variability="fixed">
      <Integer min="1" max="4" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
