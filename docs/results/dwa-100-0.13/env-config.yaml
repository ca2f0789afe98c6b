map: random
map_params: {}
map_weights: {}
obs_mode: sectors
action_mode: direct
control_period: 0.5
physics_period: 0.1
vehicle:
  length: 1.6
  diameter: 0.23
  mass_surge: 54.1
  mass_sway: 122.4
  inertia_yaw: 26.7
  damping_linear:
  - 3.0
  - 15.0
  - 3.0
  damping_quadratic:
  - 36.4
  - 71.0
  - 19.0
  thruster_x: -0.573
  thruster_sway_drag: 12.5
  thrust_forward: 30.0
  thrust_reverse: 12.6
  thruster_arm: 0.17
  thruster_time_constant: 0.8
  max_surge: 1.0
  max_reverse: 0.2
  max_yaw_rate: 0.5
  surge_gains:
  - 60.0
  - 10.0
  yaw_gains:
  - 100.0
  - 20.0
  sonar_mount: 0.7
sonar:
  range: 50.0
  bins: 100
  range_min: 0.5
  beam_width: 3.0
  beam_height: 40.0
  step: 1.8
  scan: sector
  sector:
  - -59.4
  - 59.4
  sub_rays: 7
  sound_speed: 1500.0
  ping_overhead: 0.1
  motor_step_time: 0.00025
  intensity_model: physical
  absorption: 0.2
  backscatter_obstacle: -20.0
  backscatter_seabed: -27.0
  tvg_spreading: 20.0
  speckle_looks: 4.0
  noise_level: -110.0
  ad_low: -62.0
  ad_span: 45.0
  spurious_rate: 0.0
  spurious_strength: -20.0
  spurious_length: 1.0
detector:
  type: thesis
  min_height: 110
  min_distance: 2
  shadow_level: 0
  shadow_bins: 2
  threshold: 110
  gap_bins: 3
  min_range: 1.0
memory:
  lifetime: 30.0
  capacity: 1024
navigation:
  drift: 0.01
  velocity_noise: 0.0015
  dropout_fraction: 0.0
  dropout_length: 10.0
current:
  speed: null
  direction: null
  speed_sigma: 0.02
  direction_sigma: 10.0
  time_constant: 120.0
  extra_speed: 0.0
  veer_rate: 0.0
observation:
  sectors: 24
  max_detections: 128
  goal_scale: 100.0
  costmap_cells: 48
  costmap_resolution: 1.0
  grid_resolution: 0.5
  drift_time_constant: 30.0
  drift_turn_rate: 0.1
  route_lookahead: 6.0
  route_period: 2.0
  route_inscribed_radius: 0.45
  route_inflation_radius: 2.5
  route_cost_scaling: 3.0
  route_unknown_distance: 1.5
  route_edge_margin: 1.0
  arc_count: 9
  arc_horizon: 6.0
  arc_step: 0.25
  arc_clearance: 0.7
  arc_min_speed: 0.3
reward:
  progress: 1.0
  progress_metric: straight
  success: 50.0
  collision: -50.0
  out_of_bounds: -50.0
  time: -0.1
  proximity: -1.0
  proximity_distance: 3.0
  action_change: 0.0
  safety_distance: 1.0
