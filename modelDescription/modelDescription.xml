<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the FMU's variables. build.rs reads this file and generates the
  Rust side of the interface: the variable table, the slot and value-reference constants, and
  the typed views (Inputs, Parameters, States, Outputs) the binding reads and writes, so that a
  variable the binding is not written for fails its build, naming the field.
  ScalarVariable positions (1-based) are used by ModelStructure below: keep them in step.
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="VehicleBody"
  guid="{8c4e810f-3df3-4a00-8276-176fa3c9f001}"
  description="Longitudinal body dynamics of a Proton Perdana (Eq. 1 to 4 and Table 1 of 'Simple model verification of Proton Perdana longitudinal dynamic using standard drive cycles'). Forces in, motion out. Co-Simulation (exact): inputs held over a step and integrated in closed form at any step size, stops and roll-backs split inside the step; choose it for verification, test benches and reproducible runs. Model Exchange: the host's solver integrates the states x and v (derivatives v and a) and the six energies E_* (derivatives the powers P_*) with one event indicator for stops and breakaways (a discrete mode: forward, rolling back, held by static friction, part of every FMU state); choose it to couple the car tightly to continuous models in the host; as accurate as the host's solver. Cr defaults to 0.013: the printed 0.31 gives a rolling resistance of 4.6 kN, more than the car's 2.5 kN peak traction, so the car could not move."
  author="VehicleBody developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="vehicle-body (Rust)"
  variableNamingConvention="flat"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="VehicleBody"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <CoSimulation
    modelIdentifier="VehicleBody"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Stops, starts and roll-backs located inside a step; inputs beyond the measured limits"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error: what was refused and why"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal (an internal fault)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="F_traction" valueReference="0" causality="input" variability="continuous" description="Net powertrain force at the wheels along the direction of travel, signed: negative for engine braking or regeneration while moving forward and for reverse drive from standstill (no min: the closed form integrates a signed force exactly, and F_traction_max and P_traction_max bound only the positive side)">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="F_brake" valueReference="1" causality="input" variability="continuous" description="Brake force magnitude (>= 0); opposes motion, static friction at standstill. A negative value (a controller's rounding) is clipped to 0 with one fmi2Warning per run">
      <Real unit="N" start="0" min="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="theta" valueReference="2" causality="input" variability="continuous" description="Road slope angle, positive uphill">
      <Real unit="rad" start="0" min="-1.5707963267948966" max="1.5707963267948966"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="m" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Vehicle mass (> 0)">
      <Real unit="kg" start="1524" min="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="g" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Gravitational acceleration">
      <Real unit="m/s2" start="9.81" min="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="Cr" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Rolling resistance coefficient (the paper prints 0.31, which cannot move the car; 0.013 is a normal tyre value)">
      <Real start="0.013" min="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="rho_a" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="Air density">
      <Real unit="kg/m3" start="1.202" min="0"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="A_f" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Frontal area">
      <Real unit="m2" start="2.26" min="0"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="C_d" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="Drag coefficient">
      <Real start="0.31" min="0"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="v0" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="Initial speed (negative: rolling backwards)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="x0" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="Initial position">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="F_traction_max" valueReference="11" causality="parameter" variability="tunable" initial="exact" description="Measured peak traction force (chassis dynamometer)">
      <Real unit="N" start="2500" min="0"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="F_brake_max" valueReference="12" causality="parameter" variability="tunable" initial="exact" description="Measured peak brake force (brake tester, 5850 N front + 1610 N rear)">
      <Real unit="N" start="7460" min="0"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="P_traction_max" valueReference="13" causality="parameter" variability="tunable" initial="exact" description="Measured peak wheel power (124 hp)">
      <Real unit="W" start="92500" min="0"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="clip_to_limits" valueReference="100" causality="parameter" variability="tunable" initial="exact" description="If true, the applied forces are clipped to the limits (traction to min(F_traction_max, P_traction_max/|v|) at the start of the step, brake to F_brake_max)">
      <Boolean start="false"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="v" valueReference="14" causality="output" variability="continuous" initial="calculated" description="Speed (negative when rolling backwards); under Model Exchange a continuous state, and the derivative of x">
      <Real unit="m/s" derivative="17"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="x" valueReference="15" causality="output" variability="continuous" initial="calculated" description="Distance travelled; under Model Exchange a continuous state">
      <Real unit="m"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="a" valueReference="16" causality="output" variability="continuous" initial="calculated" description="Acceleration for the current inputs, (F_traction_applied - F_brake - F_aero - F_roll - F_slope - F1 v) / (m + m_rot) while moving (0 while held at standstill); under Model Exchange the derivative of v">
      <Real unit="m/s2" derivative="16"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="F_aero" valueReference="17" causality="output" variability="continuous" initial="calculated" description="Aerodynamic drag on the air speed, 1/2 rho_a C_d A_f (v + v_wind)|v + v_wind| (Eq. 4; v_wind = 0 gives the paper's 1/2 rho_a C_d A_f v|v|); negative when a tailwind faster than the car pushes it, and the wind's force on the car at standstill">
      <Real unit="N"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="F_roll" valueReference="18" causality="output" variability="continuous" initial="calculated" description="Rolling resistance, Cr m g cos(theta) while moving (Eq. 3)">
      <Real unit="N"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="F_slope" valueReference="19" causality="output" variability="continuous" initial="calculated" description="Slope force, m g sin(theta) (Eq. 2)">
      <Real unit="N"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="F_traction_applied" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Traction force acting on the car (the input, clipped when clip_to_limits)">
      <Real unit="N"/></ScalarVariable>
    <!-- 23 --><ScalarVariable name="F_brake_applied" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Brake force magnitude acting on the car (the input, clipped when clip_to_limits)">
      <Real unit="N"/></ScalarVariable>
    <!-- 24 --><ScalarVariable name="P_traction" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Traction power at the wheels, F_traction_applied * v; under Model Exchange the derivative of E_traction">
      <Real unit="W" derivative="26"/></ScalarVariable>
    <!-- 25 --><ScalarVariable name="limit_exceeded" valueReference="101" causality="output" variability="discrete" initial="calculated" description="True while an input exceeds F_traction_max, F_brake_max or P_traction_max">
      <Boolean/></ScalarVariable>
    <!-- 26 --><ScalarVariable name="E_traction" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Work of the applied traction force on the car since initialization, the integral of F_traction_applied * v (negative while rolling back against traction); exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_traction), as accurate as the host's solver">
      <Real unit="J"/></ScalarVariable>
    <!-- 27 --><ScalarVariable name="E_brake" valueReference="24" causality="output" variability="continuous" initial="calculated" description="Energy the brake took from the car since initialization, the integral of F_brake_applied * |v| (>= 0; nothing while it holds the car at rest); exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_brake)">
      <Real unit="J"/></ScalarVariable>
    <!-- 28 --><ScalarVariable name="E_aero" valueReference="25" causality="output" variability="continuous" initial="calculated" description="Energy aerodynamic drag took from the car since initialization, the integral of F_aero * v = 1/2 rho_a C_d A_f (v + v_wind)|v + v_wind| v (>= 0 without wind, where it is 1/2 rho_a C_d A_f |v|^3; negative while a tailwind faster than the car pushes it); exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_aero)">
      <Real unit="J"/></ScalarVariable>
    <!-- 29 --><ScalarVariable name="E_roll" valueReference="26" causality="output" variability="continuous" initial="calculated" description="Energy rolling resistance took from the car since initialization, the integral of Cr m g cos(theta) |v| (>= 0); exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_roll)">
      <Real unit="J"/></ScalarVariable>
    <!-- 30 --><ScalarVariable name="E_slope" valueReference="27" causality="output" variability="continuous" initial="calculated" description="Potential energy gained since initialization, the integral of m g sin(theta) dx (positive when climbing). With the others: 1/2 (m + m_rot) (v^2 - v0^2) = E_traction - E_brake - E_aero - E_roll - E_slope - E_F1. Exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_slope)">
      <Real unit="J"/></ScalarVariable>
    <!-- 31 --><ScalarVariable name="v_wind" valueReference="28" causality="input" variability="continuous" description="Wind speed along the road, headwind positive (blowing against the direction of travel): aero drag acts on the air speed v + v_wind. At standstill the wind pushes the car only when, with the other forces, it overcomes static friction. Beyond [-100, 100] m/s (far past any surface wind) it is clipped with an fmi2Warning">
      <Real unit="m/s" start="0" min="-100" max="100"/></ScalarVariable>
    <!-- 32 --><ScalarVariable name="m_rot" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="Equivalent mass of the rotating parts (wheels, driveline), >= 0: it adds to the inertia only, (m + m_rot) dv/dt; weight, rolling resistance and slope force still use m">
      <Real unit="kg" start="0" min="0"/></ScalarVariable>
    <!-- 33 --><ScalarVariable name="F1" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="Road-load term linear in speed, >= 0: a force F1 v against the motion (zero at standstill), the B of the road load A + B v + C v^2 (see vehicle-body roadload)">
      <Real unit="N.s/m" start="0" min="0"/></ScalarVariable>
    <!-- 34 --><ScalarVariable name="E_F1" valueReference="31" causality="output" variability="continuous" initial="calculated" description="Energy the linear road-load term took from the car since initialization, the integral of F1 v^2 (>= 0; a separate term, not inside E_roll); exact over every step under Co-Simulation; under Model Exchange a continuous state (derivative P_F1)">
      <Real unit="J"/></ScalarVariable>
    <!-- 35 --><ScalarVariable name="P_brake" valueReference="32" causality="output" variability="continuous" initial="calculated" description="Power the brake takes from the car, F_brake_applied * |v| (>= 0; 0 while it holds the car at rest); under Model Exchange the derivative of E_brake, with |v| taken in the mode's direction">
      <Real unit="W" derivative="27"/></ScalarVariable>
    <!-- 36 --><ScalarVariable name="P_aero" valueReference="33" causality="output" variability="continuous" initial="calculated" description="Power aerodynamic drag takes from the car, F_aero * v (negative while a tailwind faster than the car pushes it); under Model Exchange the derivative of E_aero">
      <Real unit="W" derivative="28"/></ScalarVariable>
    <!-- 37 --><ScalarVariable name="P_roll" valueReference="34" causality="output" variability="continuous" initial="calculated" description="Power rolling resistance takes from the car, F_roll * |v| (>= 0; 0 at standstill); under Model Exchange the derivative of E_roll, with |v| taken in the mode's direction">
      <Real unit="W" derivative="29"/></ScalarVariable>
    <!-- 38 --><ScalarVariable name="P_slope" valueReference="35" causality="output" variability="continuous" initial="calculated" description="Rate of potential energy gain, F_slope * v (positive when climbing); under Model Exchange the derivative of E_slope">
      <Real unit="W" derivative="30"/></ScalarVariable>
    <!-- 39 --><ScalarVariable name="P_F1" valueReference="36" causality="output" variability="continuous" initial="calculated" description="Power the linear road-load term takes from the car, F1 v^2 (>= 0); under Model Exchange the derivative of E_F1">
      <Real unit="W" derivative="34"/></ScalarVariable>
    <!-- 40 --><ScalarVariable name="F_resist" valueReference="37" causality="output" variability="continuous" initial="calculated" description="Total road load on the car, F_aero + F_roll + F_slope + F1 v (rolling, aerodynamic, slope and linear road-load terms), positive when it opposes forward motion: moving forward, (m + m_rot) a = F_traction_applied - F_brake_applied - F_resist; at standstill the share of the holding force rolling resistance provides, as in F_roll">
      <Real unit="N"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- Outputs and Derivatives: the knowns they depend on are the inputs (1 2 3 31) and,
         under Model Exchange, the continuous states x (17), v (16) and the energies (26 to 30,
         34); at Co-Simulation's communication points the inputs only. -->
    <Outputs>
      <Unknown index="16" dependencies="16"/>
      <Unknown index="17" dependencies="17"/>
      <Unknown index="18" dependencies="1 2 3 16 31"/>
      <Unknown index="19" dependencies="16 31"/>
      <Unknown index="20" dependencies="1 2 3 31"/>
      <Unknown index="21" dependencies="3"/>
      <Unknown index="22" dependencies="1 16"/>
      <Unknown index="23" dependencies="2"/>
      <Unknown index="24" dependencies="1 16"/>
      <Unknown index="25" dependencies="1 2 16"/>
      <Unknown index="26" dependencies="26"/>
      <Unknown index="27" dependencies="27"/>
      <Unknown index="28" dependencies="28"/>
      <Unknown index="29" dependencies="29"/>
      <Unknown index="30" dependencies="30"/>
      <Unknown index="34" dependencies="34"/>
      <Unknown index="35" dependencies="2 16"/>
      <Unknown index="36" dependencies="16 31"/>
      <Unknown index="37" dependencies="3 16"/>
      <Unknown index="38" dependencies="3 16"/>
      <Unknown index="39" dependencies="16"/>
      <Unknown index="40" dependencies="1 2 3 16 31"/>
    </Outputs>
    <Derivatives>
      <Unknown index="16" dependencies="16"/>
      <Unknown index="18" dependencies="1 2 3 16 31"/>
      <Unknown index="24" dependencies="1 16"/>
      <Unknown index="35" dependencies="2 16"/>
      <Unknown index="36" dependencies="16 31"/>
      <Unknown index="37" dependencies="3 16"/>
      <Unknown index="38" dependencies="3 16"/>
      <Unknown index="39" dependencies="16"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="16" dependencies="10"/>
      <Unknown index="17" dependencies="11"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 31 32 33"/>
      <Unknown index="19" dependencies="7 8 9 10 31"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 31"/>
      <Unknown index="21" dependencies="3 4 5"/>
      <Unknown index="22" dependencies="1 10 12 14 15"/>
      <Unknown index="23" dependencies="2 13 15"/>
      <Unknown index="24" dependencies="1 10 12 14 15"/>
      <Unknown index="25" dependencies="1 2 10 12 13 14"/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies="2 10 13 15"/>
      <Unknown index="36" dependencies="7 8 9 10 31"/>
      <Unknown index="37" dependencies="3 4 5 6 10"/>
      <Unknown index="38" dependencies="3 4 5 10"/>
      <Unknown index="39" dependencies="10 33"/>
      <Unknown index="40" dependencies="1 2 3 4 5 6 7 8 9 10 31 33"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
