<?xml version="1.0" encoding="UTF-8"?>
<!-- A controller FMU written independently of edtsim (soc_controller.c): its variables carry
     the names edtsim's controller declares, so edtsim runs it in place of the built-in one
     (README.md in this folder). Value references are the enum in soc_controller.c. -->
<fmiModelDescription fmiVersion="2.0" modelName="SocController"
    guid="{6f1c3c8e-2b1a-4f5e-9d3a-5c0c0a7e11e1}"
    description="Generator controller that derates the upper load-power limit as the battery fills (example, C)"
    generationTool="hand-written (examples/fmu_controller)" variableNamingConvention="structured"
    numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="soc_controller" needsExecutionTool="false"
      canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"
      canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="ohm"><BaseUnit kg="1" m="2" s="-3" A="-2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="86400.0" stepSize="10.0"/>
  <ModelVariables>
    <ScalarVariable name="ion_current" valueReference="0" causality="parameter" variability="fixed" initial="exact"
        description="nominal ion current I_ia0 commanded"><Real unit="A" start="1.0" min="0.0"/></ScalarVariable>
    <ScalarVariable name="ion_current_cap" valueReference="1" causality="parameter" variability="fixed" initial="exact"
        description="cap of the ion-current ramp"><Real unit="A" start="2.0" min="0.0"/></ScalarVariable>
    <ScalarVariable name="p_upper_max" valueReference="2" causality="parameter" variability="fixed" initial="exact"
        description="upper load-power limit while the battery is not filling up"><Real unit="W" start="20000.0" min="0.0"/></ScalarVariable>
    <ScalarVariable name="p_upper_min" valueReference="3" causality="parameter" variability="fixed" initial="exact"
        description="upper load-power limit at soc_full and above"><Real unit="W" start="2000.0" min="0.0"/></ScalarVariable>
    <ScalarVariable name="soc_knee" valueReference="4" causality="parameter" variability="fixed" initial="exact"
        description="state of charge where derating starts"><Real unit="1" start="0.8" min="0.0" max="1.0"/></ScalarVariable>
    <ScalarVariable name="soc_full" valueReference="5" causality="parameter" variability="fixed" initial="exact"
        description="state of charge where the limit reaches p_upper_min"><Real unit="1" start="1.0" min="0.0" max="1.0"/></ScalarVariable>
    <ScalarVariable name="state_of_charge" valueReference="6" causality="input" variability="continuous"
        description="battery state of charge"><Real unit="1" start="0.5"/></ScalarVariable>
    <ScalarVariable name="setpoint_cmd" valueReference="7" causality="output" variability="continuous" initial="calculated"
        description="thruster set point (0: generator)"><Real/></ScalarVariable>
    <ScalarVariable name="power_upper_cmd" valueReference="8" causality="output" variability="continuous" initial="calculated"
        description="upper load-power limit UL"><Real unit="W"/></ScalarVariable>
    <ScalarVariable name="power_lower_cmd" valueReference="9" causality="output" variability="continuous" initial="calculated"
        description="lower load-power limit LL (0: none)"><Real unit="W"/></ScalarVariable>
    <ScalarVariable name="ion_current_cmd" valueReference="10" causality="output" variability="continuous" initial="calculated"
        description="nominal ion current I_ia0"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="ion_current_cap_cmd" valueReference="11" causality="output" variability="continuous" initial="calculated"
        description="cap of the I_ia0 ramp"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="thrust_cap_cmd" valueReference="12" causality="output" variability="continuous" initial="calculated"
        description="bare-thruster thrust cap (0: none)"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="load_resistance_cmd" valueReference="13" causality="output" variability="continuous" initial="calculated"
        description="fixed load resistance (0: not a fixed-load mode)"><Real unit="ohm"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="14" causality="output" variability="discrete" initial="calculated"
        description="operating mode: 2 = limited generator"><Integer/></ScalarVariable>
    <ScalarVariable name="protection_state" valueReference="15" causality="output" variability="discrete" initial="calculated"
        description="1 while the limit is derated, else 0"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8"/><Unknown index="9"/><Unknown index="10"/><Unknown index="11"/><Unknown index="12"/>
      <Unknown index="13"/><Unknown index="14"/><Unknown index="15"/><Unknown index="16"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="8"/><Unknown index="9"/><Unknown index="10"/><Unknown index="11"/><Unknown index="12"/>
      <Unknown index="13"/><Unknown index="14"/><Unknown index="15"/><Unknown index="16"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
