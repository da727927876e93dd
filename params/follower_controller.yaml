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
    avoidance_backend: python
    executor: events
    data_timeout_s: 0.5
