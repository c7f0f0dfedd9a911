<?xml version="1.0" encoding="UTF-8"?>
<!-- The node set's DDS Security policy, generated from the topic table (wl_msgs::topics) by scripts/reference-docs.sh: do not edit by hand. Read docs/safety.md, DDS Security. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/plant_sim">
      <profiles>
        <profile ns="/" node="plant_sim">
          <topics publish="ALLOW">
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>plant_sim/sample</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>cruise_controller/command</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/terrain_pitch">
      <profiles>
        <profile ns="/" node="terrain_pitch">
          <topics publish="ALLOW">
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/power_optimizer">
      <profiles>
        <profile ns="/" node="power_optimizer">
          <topics publish="ALLOW">
            <topic>power_optimizer/command</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/cruise_controller">
      <profiles>
        <profile ns="/" node="cruise_controller">
          <topics publish="ALLOW">
            <topic>cruise_controller/command</topic>
            <topic>cruise_controller/terms</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>power_optimizer/command</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/node_container">
      <profiles>
        <profile ns="/" node="plant_sim">
          <topics publish="ALLOW">
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>plant_sim/sample</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>cruise_controller/command</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
        <profile ns="/" node="terrain_pitch">
          <topics publish="ALLOW">
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
        <profile ns="/" node="power_optimizer">
          <topics publish="ALLOW">
            <topic>power_optimizer/command</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
        <profile ns="/" node="cruise_controller">
          <topics publish="ALLOW">
            <topic>cruise_controller/command</topic>
            <topic>cruise_controller/terms</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>power_optimizer/command</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/get_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/list_parameters</service>
            <service>~/describe_parameters</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/launch">
      <profiles>
        <profile ns="/" node="launch">
          <topics publish="ALLOW">
            <topic>cmd_vel</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cruise_controller/terms</topic>
            <topic>plant_sim/sample</topic>
            <topic>/clock</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/operator">
      <profiles>
        <profile ns="/" node="operator">
          <topics publish="ALLOW">
            <topic>cmd_vel</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>power_optimizer/command</topic>
            <topic>cruise_controller/command</topic>
            <topic>cruise_controller/terms</topic>
            <topic>plant_sim/sample</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/recorder">
      <profiles>
        <profile ns="/" node="wheel_loader_record">
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>cmd_vel</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>imu</topic>
            <topic>terrain_ahead</topic>
            <topic>power_optimizer/command</topic>
            <topic>cruise_controller/command</topic>
            <topic>cruise_controller/terms</topic>
            <topic>plant_sim/sample</topic>
            <topic>diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/clock</topic>
            <topic>/parameter_events</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
