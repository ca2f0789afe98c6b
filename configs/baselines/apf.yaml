# Artificial potential fields — the parameters of sparus_gym.baselines.apf.APFParams (all required).
k_att: 1.0  # attractive force towards the goal (constant magnitude)
k_rep: 10.0  # repulsive gain [m²]: at 4 m one cell pushes with 10 (1/4 - 1/10) / 16 = 0.09
influence: 10.0  # d0: detections farther than this do not repel [m]
min_distance: 1.0  # repulsion is evaluated no closer than this, to keep it finite [m]
cell: 0.5  # detections are merged into cells of this size before repelling [m]
heading_gain: 1.0  # yaw-rate command per radian between the heading and the force
damping: 0.5  # yaw-rate command removed per unit of normalised measured yaw rate
max_surge: 0.8  # surge command when the force points straight ahead (fraction of full)
