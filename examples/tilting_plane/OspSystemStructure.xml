<?xml version='1.0' encoding='UTF-8'?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="schedule" source="SlopeSchedule.fmu">
      <InitialValues>
        <InitialValue variable="slope_start">
          <Real value="21.5" />
        </InitialValue>
        <InitialValue variable="slope_peak">
          <Real value="33.96" />
        </InitialValue>
        <InitialValue variable="slope_end">
          <Real value="19.0" />
        </InitialValue>
        <InitialValue variable="t_hold">
          <Real value="2.0" />
        </InitialValue>
        <InitialValue variable="t_up">
          <Real value="8.0" />
        </InitialValue>
        <InitialValue variable="t_peak">
          <Real value="3.0" />
        </InitialValue>
        <InitialValue variable="t_down">
          <Real value="8.0" />
        </InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="layer" source="GranularLayer.fmu">
      <InitialValues>
        <InitialValue variable="initial">
          <String value="steady" />
        </InitialValue>
        <InitialValue variable="Gamma">
          <Real value="0.0" />
        </InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="schedule" name="slope" />
      <Variable simulator="layer" name="slope" />
    </VariableConnection>
  </Connections>
</OspSystemStructure>
