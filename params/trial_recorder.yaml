# Parameters of the trial_recorder node (defaults: formation_control/nodes/params.py,
# RecorderNodeParams).
trial_recorder:
  ros__parameters:
    bag_path: trial_bag
    n_followers: 4
