# Parameters of one follower_controller node (defaults: formation_control/nodes/params.py,
# ControllerNodeParams). Start it in the robot's namespace: --ros-args -r __ns:=/robot_0
# --params-file follower_controller.yaml. The key /**/follower_controller matches the node in
# any namespace; a bare follower_controller key would only match /follower_controller.
# The robot's limits, the formation and the model's lidar geometry come from params/world.yaml
# (passed first; its keys are declared here with the same names and defaults).
/**/follower_controller:
  ros__parameters:
    robot_index: 0
    controller: ddpg-stream
    model_dir: ""
    actor_runtime: onnx
    avoidance_backend: python
    executor: events
    sync: timer
    scan_max_age_s: 0.5
    odom_max_age_s: 0.5
    bearings_max_age_s: 0.5
    relative_max_age_s: 0.5
    stop_hold_s: 0.0
    cmd_vel_stamped: false
    scan_frame_x_m: 0.0
    scan_frame_y_m: 0.0
    scan_frame_yaw_deg: 0.0
