# DWA baseline (move_base style) — the parameters of sparus_gym.baselines.dwa.DWAParams.
# Names follow move_base where it has them; values are tuned for the Sparus II (see the comments).
# Every key is required; `sparus-gym evaluate --policy dwa` reads this file. What is the env's (the sonar's
# range, the hull, the set-point limits, the control period) the planner reads from the env config it drives in.
resolution: 0.25  # costmap cell [m]
footprint_padding: 0.335  # inscribed radius = the hull's radius (0.115 m) + this: the cell rounding (0.18) and 0.15 m for sideslip [m]
inflation_radius: 2.5  # [m]
area_margin: 1.0  # the hull keeps this much more from the area's edge than from obstacles (drift) [m]
cost_scaling_factor: 3.0  # Nav2's k in 252 exp(-k (d - r_inscribed))
unknown: free  # "free" (track_unknown_space false) or "forbidden" (only discovered cells)
unknown_obstacle_distance: 1.5  # with "free": unknown cells this close to a lethal cell plan as blocked [m]
shadow_depth: 10.0  # unknown cells this far behind a detection, in its shadow, plan as blocked [m]
mark_lifetime: 0.0  # a lethal cell marked fewer than persist_hits times is forgotten after this long (0: never) [s]
persist_hits: 2  # marks after which a lethal cell stays until a beam clears it
margin_per_metre: 0.0  # the hull keeps this much more from a mark per metre run since it was made [m/m]
dropout_drift: 0.0  # and this much more per second run without the DVL's bottom lock since [m/s]
off_course_distance: 0.0  # replan when this far from the plan (0: only when it is blocked or due) [m]
min_vel_x: 0.0  # no reversing, as move_base's default
acc_lim_x: 0.3  # surge acceleration the Sparus II reaches within a control period [m/s²]
acc_lim_theta: 0.4  # [rad/s²]
min_vel_trans: 0.1  # no "creep" sample slower than this unless it turns
min_vel_theta: 0.1  # [rad/s]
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
local_costmap_size: 30.0  # width of the square window around the vehicle the critics' grid covers [m]
replan_period: 5.0  # [s]
oscillation_reset_dist: 0.3  # [m]
controller_patience: 3.0  # stuck this long before a recovery [s]
oscillation_timeout: 30.0  # no progress of oscillation_distance for this long starts a recovery [s]
oscillation_distance: 2.0  # [m]
conservative_reset_dist: 3.0  # [m]
aggressive_reset_dist: 1.6  # [m]
backout_distance: 12.0  # a back-out reverses along the stern until the hull can pivot, this far at most [m]
dead_end_radius: 6.0  # cells this close to where a recovery began cost the most to plan through [m]
drift_time_constant: 30.0  # the current's estimate forgets readings this old [s]
surge_time_constant: 1.0  # the env's surge steps 0.5 -> 1.0 m/s reach 64 % in 1 s (first-order fit) [s]
yaw_time_constant: 0.75  # the env's yaw-rate steps, fitted likewise over 6 s rollouts [s]
sway_time_constant: 3.0  # sideslip decays in m_v / (Y_v + Y_vv |v|) = 122.4 / (15 + 96 * 0.3) ≈ 3 s [s]
