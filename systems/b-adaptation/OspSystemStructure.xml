<?xml version="1.0" encoding="utf-8"?>
<!-- Scenario b-adaptation, variant adaptive: written by tools/systems.py from the scenario file; do not edit by hand. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.0005</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="plant1" source="../../build/fmus/cft_plant.fmu" stepSize="0.0005">
      <InitialValues>
        <InitialValue variable="robot"><Integer value="1"/></InitialValue>
        <InitialValue variable="encoder_resolution[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[2]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[3]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[4]"><Real value="0.0"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="plant2" source="../../build/fmus/cft_plant.fmu" stepSize="0.0005">
      <InitialValues>
        <InitialValue variable="robot"><Integer value="2"/></InitialValue>
        <InitialValue variable="encoder_resolution[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[2]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[3]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="encoder_resolution[4]"><Real value="0.0"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="controller1" source="../../build/fmus/cft_controller.fmu" stepSize="0.0005">
      <InitialValues>
        <InitialValue variable="robot"><Integer value="1"/></InitialValue>
        <InitialValue variable="theta_rel_error[1]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="theta_rel_error[5]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="theta_rel_error[9]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="k_schedule_n"><Integer value="2"/></InitialValue>
        <InitialValue variable="k_schedule_t[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="k_schedule_k[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="k_schedule_t[2]"><Real value="200.0"/></InitialValue>
        <InitialValue variable="k_schedule_k[2]"><Real value="0.1"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="controller2" source="../../build/fmus/cft_controller.fmu" stepSize="0.0005">
      <InitialValues>
        <InitialValue variable="robot"><Integer value="2"/></InitialValue>
        <InitialValue variable="theta_rel_error[1]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="theta_rel_error[5]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="theta_rel_error[9]"><Real value="0.5"/></InitialValue>
        <InitialValue variable="k_schedule_n"><Integer value="2"/></InitialValue>
        <InitialValue variable="k_schedule_t[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="k_schedule_k[1]"><Real value="0.0"/></InitialValue>
        <InitialValue variable="k_schedule_t[2]"><Real value="200.0"/></InitialValue>
        <InitialValue variable="k_schedule_k[2]"><Real value="0.1"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[1]"/>
      <Variable simulator="controller1" name="q[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[1]"/>
      <Variable simulator="controller1" name="q_other[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller1" name="tau[1]"/>
      <Variable simulator="plant1" name="tau[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[2]"/>
      <Variable simulator="controller1" name="q[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[2]"/>
      <Variable simulator="controller1" name="q_other[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller1" name="tau[2]"/>
      <Variable simulator="plant1" name="tau[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[3]"/>
      <Variable simulator="controller1" name="q[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[3]"/>
      <Variable simulator="controller1" name="q_other[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller1" name="tau[3]"/>
      <Variable simulator="plant1" name="tau[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[4]"/>
      <Variable simulator="controller1" name="q[4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[4]"/>
      <Variable simulator="controller1" name="q_other[4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller1" name="tau[4]"/>
      <Variable simulator="plant1" name="tau[4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[1]"/>
      <Variable simulator="controller2" name="q[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[1]"/>
      <Variable simulator="controller2" name="q_other[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller2" name="tau[1]"/>
      <Variable simulator="plant2" name="tau[1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[2]"/>
      <Variable simulator="controller2" name="q[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[2]"/>
      <Variable simulator="controller2" name="q_other[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller2" name="tau[2]"/>
      <Variable simulator="plant2" name="tau[2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[3]"/>
      <Variable simulator="controller2" name="q[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[3]"/>
      <Variable simulator="controller2" name="q_other[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller2" name="tau[3]"/>
      <Variable simulator="plant2" name="tau[3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant2" name="q_meas[4]"/>
      <Variable simulator="controller2" name="q[4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="plant1" name="q_meas[4]"/>
      <Variable simulator="controller2" name="q_other[4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller2" name="tau[4]"/>
      <Variable simulator="plant2" name="tau[4]"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
