<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Ship" guid="{b943a9b3-6ff1-5553-923a-a88090e74103}" description="SR-108 container ship, 4-DOF (surge, sway, yaw, roll) manoeuvring model: Sohn &amp; Kim's roll coupling on Son &amp; Nomoto's data, with steering gear and shaft dynamics" author="shipfmu developers" version="0.1.0" license="MIT" generationTool="shipfmu 0.1.0 (pythonfmu runtime)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Ship" needsExecutionTool="true" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="kn" factor="1.9438444924406046"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit rad="1" s="-1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
      <DisplayUnit name="kN" factor="0.001"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kN.m" factor="0.001"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="RollModel">
      <Enumeration>
        <Item name="sohn_kim" value="1" description="Sohn &amp; Kim's |v|phi, |r|phi roll coupling and K_H = K_phi phi - z_H Y_H (default)"/>
        <Item name="son_nomoto" value="2" description="Son &amp; Nomoto's cubic roll coupling and their own K-derivatives"/>
        <Item name="frozen_roll" value="3" description="3-DOF surge-sway-yaw model with p = phi = 0"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Validity warnings (fmi2Warning status): reverse rpm, low speed, large roll, saturated rpm."/>
    <Category name="logStatusError" description="Refusals (fmi2Error status): bad inputs, parameters, calls and FMU states, and rejected steps."/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="1200.0" stepSize="0.1"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="rudder" valueReference="0" description="Commanded rudder angle, positive = starboard turn; saturated at rudder_max" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="rpm" valueReference="1" description="Commanded propeller speed; saturated at 160 rpm; negative = reverse (outside the data)" causality="input" variability="continuous">
      <Real unit="rpm" start="70.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="GM" valueReference="2" description="Metacentric height" causality="input" variability="continuous">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="X_ext" valueReference="3" description="External surge force on the ship, body x axis (forward)" causality="input" variability="continuous">
      <Real unit="N" displayUnit="kN" min="-10000000.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="Y_ext" valueReference="4" description="External sway force on the ship, body y axis (starboard)" causality="input" variability="continuous">
      <Real unit="N" displayUnit="kN" min="-10000000.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="K_ext" valueReference="5" description="External roll moment about G, positive starboard side down" causality="input" variability="continuous">
      <Real unit="N.m" displayUnit="kN.m" min="-2000000000.0" max="2000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="N_ext" valueReference="6" description="External yaw moment about G, positive bow to starboard" causality="input" variability="continuous">
      <Real unit="N.m" displayUnit="kN.m" min="-2000000000.0" max="2000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="x" valueReference="7" description="Position of G, North (earth x axis)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="y" valueReference="8" description="Position of G, East (earth y axis)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="psi" valueReference="9" description="Heading from North, clockwise positive, unwrapped" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="phi" valueReference="10" description="Roll angle, positive = starboard side down" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="u" valueReference="11" description="Surge velocity (body x, forward)" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="kn"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="v" valueReference="12" description="Sway velocity (body y, starboard)" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="kn"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="r" valueReference="13" description="Yaw rate, positive = turning to starboard" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="p" valueReference="14" description="Roll rate" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="rudder_angle" valueReference="15" description="Actual rudder angle (steering-gear output)" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="shaft_rpm" valueReference="16" description="Actual propeller shaft speed" causality="output" variability="continuous">
      <Real unit="rpm"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="U" valueReference="17" description="Speed through the water sqrt(u^2 + v^2)" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="kn"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="beta" valueReference="18" description="Drift angle atan2(-v, u), positive in a steady starboard turn" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="roll_model" valueReference="19" description="Roll-coupling model: 1 sohn_kim, 2 son_nomoto, 3 frozen_roll" causality="parameter" variability="fixed">
      <Enumeration declaredType="RollModel" start="1"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="rudder_max" valueReference="20" description="Rudder angle limit delta_max" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="0.0" max="1.5707963267948966" start="0.6108652381980153"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="rudder_rate_max" valueReference="21" description="Rudder rate limit" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="deg/s" min="0.0" max="1.5707963267948966" start="0.08726646259971647"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="h_max" valueReference="22" description="Largest internal RK4 step; each communication step is split into equal steps no larger than this" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="0.5" start="0.05"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="U_min" valueReference="23" description="Floor of the speed U used in the non-dimensionalisation" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.01" max="3.0" start="0.5"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="x0" valueReference="24" description="Initial North position of G" causality="parameter" variability="fixed">
      <Real unit="m" min="-10000000.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="y0" valueReference="25" description="Initial East position of G" causality="parameter" variability="fixed">
      <Real unit="m" min="-10000000.0" max="10000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="psi0" valueReference="26" description="Initial heading" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="-6.283185307179586" max="6.283185307179586" start="0.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="start_steady" valueReference="27" description="Start at the steady straight-running speed for the initial rpm (found at initialisation); false: start at u0" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="u0" valueReference="28" description="Initial surge velocity when start_steady is false" causality="parameter" variability="fixed">
      <Real unit="m/s" displayUnit="kn" min="0.0" max="20.0" start="7.3"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="rudder0" valueReference="29" description="Initial actual rudder angle, within +-rudder_max" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="-1.5707963267948966" max="1.5707963267948966" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="Y_vphi" valueReference="30" description="Sohn &amp; Kim Y'_v|phi| coefficient (of |v'| phi)" causality="parameter" variability="fixed">
      <Real min="-0.03" max="0.03" start="0.0033095"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="Y_rphi" valueReference="31" description="Sohn &amp; Kim Y'_r|phi| coefficient (of |r'| phi)" causality="parameter" variability="fixed">
      <Real min="-0.03" max="0.03" start="0.0014893"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="N_vphi" valueReference="32" description="Sohn &amp; Kim N'_v|phi| coefficient (of |v'| phi)" causality="parameter" variability="fixed">
      <Real min="-0.03" max="0.03" start="-0.0046639"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="N_rphi" valueReference="33" description="Sohn &amp; Kim N'_r|phi| coefficient (of |r'| phi)" causality="parameter" variability="fixed">
      <Real min="-0.03" max="0.03" start="-0.001998"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="free_surface" valueReference="34" description="Nonaka's free-surface (Froude-number) correction of Y_v, N_v, Y_r, N_r: scaled by R(Fn)/R(Fn_ref)" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="Fn_ref" valueReference="35" description="Froude number of the captive tests the derivatives come from (default: the standard start, 7.33 m/s)" causality="parameter" variability="fixed">
      <Real min="0.05" max="0.6" start="0.177"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="Fn" valueReference="36" description="Froude number U/sqrt(g L)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="37" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="37"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
