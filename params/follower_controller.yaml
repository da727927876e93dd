# Parameters of one follower_controller node (defaults: formation_control/nodes/params.py,
# ControllerNodeParams). Start it in the robot's namespace: --ros-args -r __ns:=/robot_0
# --params-file follower_controller.yaml. The key /**/follower_controller matches the node in
# any namespace; a bare follower_controller key would only match /follower_controller.
/**/follower_controller:
  ros__parameters:
    robot_index: 0
    slot_angles_deg: [0.0, 90.0, 180.0, 270.0]
    formation_radius_m: 2.1
    controller: ddpg-stream
    model_dir: ""
    avoidance_backend: python
    executor: events
    data_timeout_s: 0.5
    dt_s: 0.1
    v_max_mps: 0.5
    omega_max_radps: 0.2
    a_max_mps2: 0.3125
    beta_max_radps2: 0.4
    connection_zone_m: 7.0
    lidar_n_beams: 120
    lidar_angle_min_deg: -180.0
    lidar_angle_increment_deg: 3.0
    lidar_range_max_m: 2.0
