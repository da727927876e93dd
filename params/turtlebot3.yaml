# follower_controller on a TurtleBot3-like robot: its LDS lidar (360 beams over 0..2 pi,
# 0.12-3.5 m, about 5 Hz) feeds the controller through the node's resampler, whatever its
# geometry; the lidar_* keys of params/world.yaml are the geometry the model was trained on,
# not the robot's. Start it with launch/robot.launch.py (which passes world.yaml first, then
# this file), or: ros2 run formation_control follower_controller --ros-args
#   --params-file <share>/params/world.yaml --params-file <share>/params/turtlebot3.yaml
#   -r __ns:=/robot_0 -r scan:=/scan -r odom:=/odom -r cmd_vel:=/cmd_vel
# The keys below win over a bare -p on that command line (rcl: a node-specific key outranks
# /**): change them in a copy (robot.launch.py params_file:=...), a later --params-file, or
# with robot.launch.py's arguments (sync:=scan, scan_frame_x_m:=...). Doubles are written with
# a point (180.0, not 180).
# The robot's limits stay the world's: the shipped policies were trained for them (a model
# refuses other accelerations). A robot with other limits needs a policy trained for them,
# or controller: stream-controller.
/**/follower_controller:
  ros__parameters:
    robot_index: 0
    controller: ddpg-stream
    sync: timer                # a step every dt_s from the latest input of each kind
    scan_max_age_s: 0.5        # two LDS revolutions at 5 Hz are 0.4 s
    odom_max_age_s: 0.2
    bearings_max_age_s: 0.5
    relative_max_age_s: 0.5
    stop_hold_s: 0.5           # then quiet, so twist_mux (or a joystick) can take over
    cmd_vel_stamped: false     # true for ros2_control's diff_drive_controller in Jazzy
    scan_frame_x_m: -0.032     # base_scan in base_link: the burger's scan_joint (waffle: -0.064)
