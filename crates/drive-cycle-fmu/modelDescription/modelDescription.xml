<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for DriveCycle.fmu's variables. build.rs reads this file and
  generates the Rust side of the interface (variable table, constants, the typed views the binding
  reads and writes): a variable the binding is not written for fails its build, naming the field.
  ScalarVariable positions (1-based) are used by ModelStructure.

  `cycle` is an Integer with the declared type CycleCode, not an FMI Enumeration: libcosim 0.0.6
  ignores Enumeration variables ("FMI 2.0 Enumeration variable type not supported"), drops any
  binding to them with only a warning, and aborts the process on an ssv:Enumeration value; fmpy's
  SSP runner cannot set Enumeration literals either. An Integer with min/max and a declared type
  whose description names the codes works in both engines and in fmpy validate. The codes are the
  order of drive_cycles::BUILTIN_NAMES (a unit test checks).
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="DriveCycle"
  guid="{c648e839-6e8f-4401-ac41-8aef6ae3b7bc}"
  description="A standard drive cycle as a speed schedule: the linear interpolant of the cycle's 1 Hz samples (resources/*.csv, the regulation's data; see resources/README.md), exact at every communication point. Chosen by the parameter cycle: 1 = UDDS, 2 = HWFET, 3 = WLTC class 2. The schedule's time is the simulation time."
  author="VehicleBody developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="vehicle-body (Rust)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="DriveCycle"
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
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="CycleCode" description="The drive cycle: 1 = UDDS (EPA urban), 2 = HWFET (EPA highway), 3 = WLTC class 2 (UN GTR 15)">
      <Integer min="1" max="3"/>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="The cycle loaded, and its end"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error: what was refused and why"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal (an internal fault)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1369" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="cycle" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="The drive cycle: 1 = UDDS, 2 = HWFET, 3 = WLTC class 2 (an Integer, not an Enumeration: libcosim cannot set Enumerations)">
      <Integer declaredType="CycleCode" start="1" min="1" max="3"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="t_end" valueReference="0" causality="calculatedParameter" variability="fixed" initial="calculated" description="The cycle's duration: its last sample time">
      <Real unit="s"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="v_ref" valueReference="1" causality="output" variability="continuous" initial="calculated" description="Schedule speed, the linear interpolant of the samples (held at the last sample after the end)">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="a_ref" valueReference="2" causality="output" variability="discrete" initial="calculated" description="Schedule acceleration: the slope of the interval that starts at or before now, looking forward (0 from the end on), so that v_ref + a_ref h is the schedule h later inside the interval">
      <Real unit="m/s2"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="theta_ref" valueReference="3" causality="output" variability="discrete" initial="calculated" description="Road grade of the schedule, positive uphill; 0: none of the shipped cycles carries grade">
      <Real unit="rad"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="done" valueReference="0" causality="output" variability="discrete" initial="calculated" description="True from the cycle's end on">
      <Boolean/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="4" dependencies="1"/>
      <Unknown index="5" dependencies="1"/>
      <Unknown index="6" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
