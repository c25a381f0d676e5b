<?xml version="1.0" encoding="UTF-8"?>
<!-- SR-108 alone: the 35 deg turning circle at GM 0.3 m with the son_nomoto roll model, the run of the
     reference set (tests/data/reference/runs/turn_d35_gm0.3.csv). roll_model is an FMI Integer
     parameter (libcosim ignores Enumeration variables), set here like any Integer.
     Build Ship.fmu next to this file first: python examples/osp/run_osp.py -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.1</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="ship" source="Ship.fmu">
      <InitialValues>
        <InitialValue variable="roll_model"><Integer value="2"/></InitialValue>
        <InitialValue variable="GM"><Real value="0.3"/></InitialValue>
        <InitialValue variable="rudder_max"><Real value="0.6108652381980153"/></InitialValue>
        <InitialValue variable="rudder"><Real value="0.6108652381980153"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections/>
</OspSystemStructure>
