<?xml version="1.0" encoding="utf-8" ?>
<!-- OSP-IS variable groups of the example environment FMU (Environment.fmu). Directions clockwise from
     North: the current's is the direction it flows TOWARDS, the wind's the direction it comes FROM. -->
<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups>
    <LinearVelocity name="current_speed">
      <Variable ref="current_speed"/>
    </LinearVelocity>
    <AngularDisplacement name="current_direction">
      <Variable ref="current_direction"/>
    </AngularDisplacement>
    <LinearVelocity name="wind_speed">
      <Variable ref="wind_speed"/>
    </LinearVelocity>
    <AngularDisplacement name="wind_direction">
      <Variable ref="wind_direction"/>
    </AngularDisplacement>
  </VariableGroups>
</OspModelDescription>
