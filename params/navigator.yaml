# Parameters of the navigator node (defaults: formation_control/nodes/params.py, NavigatorNodeParams;
# the navigator's limits and goal drawing come from WorldParams, see world.yaml).
navigator:
  ros__parameters:
    world_seed: 0
    goals_xy_m: []
