<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for Driver.fmu's variables. build.rs reads this file and generates
  the Rust side of the interface (variable table, constants, the typed views the binding reads
  and writes): a variable the binding is not written for fails its build, naming the field.
  ScalarVariable positions (1-based) are used by ModelStructure.
  The default gains are those of vehicle_driver::DriverConfig::for_mass(m) at the default mass
  (Kp = m / 1 s, Ki = Kp / 4 s); the vehicle defaults are the physics' (Table 1, Cr = 0.013);
  unit tests check both.
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Driver"
  guid="{078d9eb4-33da-47eb-814a-b21d231f56b2}"
  description="The drive-cycle driver of the VehicleBody test bench: feedforward from the road load of the vehicle it assumes plus PI on the speed error with anti-windup, within the measured limits (traction at most min(F_traction_max, P_traction_max/|v|), braking at most F_brake_max). A sampled-data controller: each step it samples v_ref, a_ref and v at its start, commands the step from v_ref to v_ref + a_ref h, and holds that command on its outputs from the end of the step, so in a Jacobi co-simulation the body receives it over the next step (a one-step delay). Before the first step the outputs are 0."
  author="VehicleBody developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="vehicle-body (Rust)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="Driver"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Steps in which a limit cut the driver's request"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error: what was refused and why"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal (an internal fault)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="v_ref" valueReference="0" causality="input" variability="continuous" description="Schedule speed at the start of the step (DriveCycle.v_ref)">
      <Real unit="m/s" start="0" min="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="a_ref" valueReference="1" causality="input" variability="continuous" description="Schedule acceleration over the step, looking forward (DriveCycle.a_ref): the step's schedule goes from v_ref to v_ref + a_ref h">
      <Real unit="m/s2" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="v" valueReference="2" causality="input" variability="continuous" description="Measured speed of the car at the start of the step (VehicleBody.v)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="Kp" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Proportional gain on the speed error (default m / 1 s)">
      <Real unit="N.s/m" start="1524" min="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="Ki" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Integral gain on the speed error (default Kp / 4 s)">
      <Real unit="N/m" start="381" min="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="m" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Mass of the vehicle the feedforward assumes (> 0)">
      <Real unit="kg" start="1524" min="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="g" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="Gravitational acceleration the feedforward assumes">
      <Real unit="m/s2" start="9.81" min="0"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="Cr" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Rolling resistance coefficient the feedforward assumes">
      <Real start="0.013" min="0"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="rho_a" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="Air density the feedforward assumes">
      <Real unit="kg/m3" start="1.202" min="0"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="A_f" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="Frontal area the feedforward assumes">
      <Real unit="m2" start="2.26" min="0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="C_d" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="Drag coefficient the feedforward assumes">
      <Real start="0.31" min="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="theta" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="Road slope the feedforward assumes, positive uphill">
      <Real unit="rad" start="0" min="-1.5707963267948966" max="1.5707963267948966"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="F_traction_max" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="Traction limit (chassis dynamometer)">
      <Real unit="N" start="2500" min="0"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="F_brake_max" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="Brake force limit (brake tester)">
      <Real unit="N" start="7460" min="0"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="P_traction_max" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="Wheel power limit: traction at most P_traction_max / |v|">
      <Real unit="W" start="92500" min="0"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="F_traction" valueReference="15" causality="output" variability="discrete" initial="calculated" description="Traction force commanded (>= 0), held from the end of the step that computed it">
      <Real unit="N"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="F_brake" valueReference="16" causality="output" variability="discrete" initial="calculated" description="Brake force commanded (>= 0), held from the end of the step that computed it">
      <Real unit="N"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="F_request" valueReference="17" causality="output" variability="discrete" initial="calculated" description="The request before the limits, feedforward + Kp e + integral (positive: traction)">
      <Real unit="N"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="integral" valueReference="18" causality="local" variability="discrete" initial="calculated" description="The PI integrator, N (held while a limit binds and the error pushes further into it)">
      <Real unit="N"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="m_rot" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Equivalent mass of the rotating parts the feedforward assumes, >= 0 (VehicleBody.m_rot)">
      <Real unit="kg" start="0" min="0"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="F1" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="Road-load term linear in speed the feedforward assumes, >= 0 (VehicleBody.F1)">
      <Real unit="N.s/m" start="0" min="0"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
