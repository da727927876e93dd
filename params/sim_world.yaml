# Parameters of the sim_world node itself (defaults: formation_control/nodes/params.py,
# SimNodeParams). The world it simulates: params/world.yaml (passed first).
sim_world:
  ros__parameters:
    world_seed: 0
    steps: 0
    executor: events
    mode: lockstep
    lockstep_deadline_s: 2.0
    command_interface: accel
    min_scan_subscribers: 1
    discovery_timeout_s: 60.0
    wait_for_recorder: false
    cmd_timeout_s: 0.5
    publish_tf: true
