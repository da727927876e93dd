# Parameters of the trial_recorder node (defaults: formation_control/nodes/params.py,
# RecorderNodeParams). n_followers comes from params/world.yaml (passed first).
trial_recorder:
  ros__parameters:
    bag_path: ""
    executor: events
    flush_every_s: 0.5
