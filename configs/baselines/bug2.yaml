# Bug2 — the parameters of sparus_gym.baselines.bug2.Bug2Params (all required).
hit_distance: 3.0  # an obstacle this close ahead ends motion along the M-line [m]
hit_cone: 30.0  # half-angle of "ahead" [deg]
wall_distance: 1.5  # stand-off kept while following the boundary [m]
front_distance: 2.5  # while following, an obstacle this close ahead turns the vehicle to port [m]
wall_gain: 0.4  # heading correction per metre of stand-off error [rad/m]
mline_tolerance: 1.0  # on the M-line when this close to it [m]
leave_margin: 1.0  # leave only if this much closer to the goal than at the hit point [m]
clear_distance: 2.5  # the way to the goal must be free this far to leave [m]
loop_radius: 2.0  # back within this of the hit point after going away: unreachable [m]
follow_surge: 0.4  # surge command while following (fraction of full)
go_surge: 0.8  # surge command on the M-line
heading_gain: 1.0  # yaw-rate command per radian of heading error
damping: 0.5  # yaw-rate command removed per unit of normalised measured yaw rate
