<?xml version="1.0" encoding="utf-8" ?>
<!-- OSP-IS variable groups of the SR-108 ship FMU (Ship.fmu). Earth axes: x North, y East;
     body axes: x forward, y starboard; angles in rad, positive clockwise / starboard down.
     current_direction: where the current flows TOWARDS; wind_direction: where the wind comes FROM. -->
<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups>
    <LinearDisplacement name="position">
      <Variable ref="x"/>
      <Variable ref="y"/>
    </LinearDisplacement>
    <AngularDisplacement name="attitude">
      <Variable ref="phi"/>
      <Variable ref="psi"/>
    </AngularDisplacement>
    <LinearVelocity name="body_velocity">
      <Variable ref="u"/>
      <Variable ref="v"/>
    </LinearVelocity>
    <AngularVelocity name="body_angular_velocity">
      <Variable ref="p"/>
      <Variable ref="r"/>
    </AngularVelocity>
    <ShaftSpeed name="shaft_speed">
      <Variable ref="shaft_rpm"/>
    </ShaftSpeed>
    <ShaftSpeed name="shaft_speed_order">
      <Variable ref="rpm"/>
    </ShaftSpeed>
    <AngularDisplacement name="rudder_order">
      <Variable ref="rudder"/>
    </AngularDisplacement>
    <AngularDisplacement name="rudder_angle">
      <Variable ref="rudder_angle"/>
    </AngularDisplacement>
    <Force name="external_force">
      <Variable ref="X_ext"/>
      <Variable ref="Y_ext"/>
    </Force>
    <Torque name="external_moment">
      <Variable ref="K_ext"/>
      <Variable ref="N_ext"/>
    </Torque>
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
    <LinearVelocity name="velocity_over_ground">
      <Variable ref="sog"/>
    </LinearVelocity>
    <AngularDisplacement name="course_over_ground">
      <Variable ref="cog"/>
    </AngularDisplacement>
    <Force name="wind_force">
      <Variable ref="X_wind"/>
      <Variable ref="Y_wind"/>
    </Force>
    <Torque name="wind_moment">
      <Variable ref="K_wind"/>
      <Variable ref="N_wind"/>
    </Torque>
  </VariableGroups>
</OspModelDescription>
