# DWA baseline (move_base style) — the parameters of sparus_gym.baselines.dwa.DWAParams.
# Names follow move_base where it has them; values are tuned for the Sparus II (see the comments).
# Every key is required; `sparus-gym evaluate --policy dwa` reads this file.
resolution: 0.25  # costmap cell [m]
margin: 25.0  # costmap extends this far beyond the start–goal box [m]
hull_half_length: 0.685  # half the distance between the hull's end-cap centres [m]
inscribed_radius: 0.3  # hull radius 0.115 + padding 0.185 (covers the cell rounding) [m]
inflation_radius: 2.5  # [m]
cost_scaling_factor: 3.0  # Nav2's k in 252 exp(-k (d - r_inscribed))
unknown: free  # "free" (track_unknown_space false) or "forbidden" (only discovered cells)
max_vel_x: 1.0  # [m/s] (the env's full-ahead set-point)
min_vel_x: 0.0  # no reversing, as move_base's default
max_vel_theta: 0.5  # [rad/s] (the env's full yaw set-point)
acc_lim_x: 0.3  # surge acceleration the Sparus II reaches within a control period [m/s²]
acc_lim_theta: 0.4  # [rad/s²]
min_vel_trans: 0.1  # no "creep" sample slower than this unless it turns
min_vel_theta: 0.1  # [rad/s]
control_period: 0.5  # the env's agent period: the dynamic window spans this [s]
window_from: measured  # centre the dynamic window on the "measured" velocity or the last "command"
vx_samples: 6
vth_samples: 15
sim_time: 6.0  # rollout horizon [s]
sim_step: 0.25  # rollout time step [s]
path_distance_bias: 0.6
goal_distance_bias: 0.8
occdist_scale: 0.05
forward_point_distance: 0.8  # the "nose" point ahead of the centre [m]
local_goal_distance: 12.0  # the local goal is this far along the plan [m]
replan_period: 5.0  # [s]
oscillation_reset_dist: 0.3  # [m]
controller_patience: 3.0  # stuck this long before a recovery [s]
conservative_reset_dist: 3.0  # [m]
aggressive_reset_dist: 1.6  # [m]
sonar_range: 50.0  # [m]
