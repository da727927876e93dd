# The simulated world of the ROS trial: one file for every node that needs the world's values
# (sim_world, navigator, every follower_controller, trial_recorder); `/**` reaches every node,
# and each takes the keys it declares. Defaults (the paper's settings): sim_world/params.py
# (WorldParams). Also read by `formation-control simulate|evaluate|train --params`.
/**:
  ros__parameters:
    dt_s: 0.1
    n_followers: 4
    formation_radius_m: 2.1
    slot_angles_deg: [0.0, 90.0, 180.0, 270.0]
    v_max_mps: 0.5
    omega_max_radps: 0.2
    a_max_mps2: 0.3125
    beta_max_radps2: 0.4
    body_radius_m: 0.0707
    nav_v_max_mps: 0.35
    nav_omega_max_radps: 0.06
    nav_a_max_mps2: 0.1
    nav_heading_gain: 0.5
    nav_goal_min_m: 10.0
    nav_goal_max_m: 20.0
    nav_goal_spread_deg: 60.0
    nav_goal_tolerance_m: 1.0
    noise_scale: 1.0
    process_noise_cov: [1.0e-2, 1.0e-2, 1.0e-4, 3.2e-4, 3.2e-6]
    lidar_n_beams: 120
    lidar_angle_min_deg: -180.0
    lidar_angle_increment_deg: 3.0
    lidar_range_min_m: 0.0
    lidar_range_max_m: 2.0
    lidar_noise_std_m: 0.2
    connection_zone_m: 7.0
    range_noise_std_m: 0.0
    bearing_noise_std_rad: 0.0
    obstacles_min: 1
    obstacles_max: 5
    obstacle_radius_min_m: 0.1
    obstacle_radius_max_m: 0.5
    area_half_width_m: 7.0
    d_risk_m: 0.7
    d_stop_m: 0.4
    respawn_ahead_m: 4.2
