# VFH+ — the parameters of sparus_gym.baselines.vfh.VFHParams (all required). Player/Orca defaults
# where they carry over, scaled to the Sparus II and its 50 m sonar. The hull's size and the set-point
# limits come from the env config the policy drives in.
sectors: 72  # 5° sectors (Player sector_angle 5°)
cell: 0.5  # certainty-grid cell [m]
certainty_max: 5  # cells seen in 5 or more pings weigh the same
window: 15.0  # active window radius [m]
safety_distance: 0.7  # [m]
threshold_low: 2.0
threshold_high: 6.0
wide_valley: 16  # s_max (paper): 80°
mu_goal: 5.0  # μ1 > μ2 + μ3, goal-oriented (paper)
mu_heading: 2.0
mu_previous: 2.0
max_surge: 0.8  # fraction of full surge through a wide valley
narrow_surge: 0.4  # through a narrow one
heading_gain: 1.0  # yaw-rate command per radian of heading error
damping: 0.5  # yaw-rate command removed per unit of normalised measured yaw rate
