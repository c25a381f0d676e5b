<?xml version="1.0" encoding="UTF-8"?>
<!-- SR-108 with a heading autopilot (30 deg course change at t = 60 s), an earth-fixed side load and an
     environment: a 0.5 m/s current towards East and a 12 m/s westerly with gusts (seed 1) ramped in over
     120 s, the wind veering 30 deg from t = 120 s to 180 s. examples/ssp/SystemStructure.ssd is the same system.
     Build the FMUs next to this file first: python examples/osp/run_osp.py -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="ship" source="Ship.fmu">
      <InitialValues>
        <InitialValue variable="GM"><Real value="0.3"/></InitialValue>
        <InitialValue variable="rpm"><Real value="70"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="autopilot" source="Autopilot.fmu">
      <InitialValues>
        <InitialValue variable="psi_order1"><Real value="0.5235987755982988"/></InitialValue>
        <InitialValue variable="t_change"><Real value="60"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="current" source="CurrentLoad.fmu">
      <InitialValues>
        <InitialValue variable="F_east"><Real value="150000"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="environment" source="Environment.fmu">
      <InitialValues>
        <InitialValue variable="current_speed_mean"><Real value="0.5"/></InitialValue>
        <InitialValue variable="current_direction_mean"><Real value="1.5707963267948966"/></InitialValue>
        <InitialValue variable="wind_speed_mean"><Real value="12"/></InitialValue>
        <InitialValue variable="wind_direction_mean"><Real value="4.71238898038469"/></InitialValue>
        <InitialValue variable="wind_direction_change"><Real value="0.5235987755982988"/></InitialValue>
        <InitialValue variable="t_wind_change"><Real value="120"/></InitialValue>
        <InitialValue variable="t_wind_change_ramp"><Real value="60"/></InitialValue>
        <InitialValue variable="gust_seed"><Integer value="1"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="ship" name="psi"/>
      <Variable simulator="autopilot" name="psi"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="ship" name="r"/>
      <Variable simulator="autopilot" name="r"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="autopilot" name="rudder"/>
      <Variable simulator="ship" name="rudder"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="ship" name="psi"/>
      <Variable simulator="current" name="psi"/>
    </VariableConnection>
    <!-- OSP-IS group connection: the load's Force group to the ship's external_force group -->
    <VariableGroupConnection>
      <VariableGroup simulator="current" name="force"/>
      <VariableGroup simulator="ship" name="external_force"/>
    </VariableGroupConnection>
    <!-- the environment to the ship's environment inputs, group by group (OSP-IS groups of one variable) -->
    <VariableGroupConnection>
      <VariableGroup simulator="environment" name="current_speed"/>
      <VariableGroup simulator="ship" name="current_speed"/>
    </VariableGroupConnection>
    <VariableGroupConnection>
      <VariableGroup simulator="environment" name="current_direction"/>
      <VariableGroup simulator="ship" name="current_direction"/>
    </VariableGroupConnection>
    <VariableGroupConnection>
      <VariableGroup simulator="environment" name="wind_speed"/>
      <VariableGroup simulator="ship" name="wind_speed"/>
    </VariableGroupConnection>
    <VariableGroupConnection>
      <VariableGroup simulator="environment" name="wind_direction"/>
      <VariableGroup simulator="ship" name="wind_direction"/>
    </VariableGroupConnection>
  </Connections>
</OspSystemStructure>
