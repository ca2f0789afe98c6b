"""What the planners share, on the sonar's picture of the world: the occupancy grid and its
inflation (``costmap``, ``route``), the global plan (``global_planner``, the route planner of the
observations in ``route``), the rollouts of candidate commands (``arcs``), the vehicle's progress
along a plan (``progress``) and the platform a planner reads from the env config (``platform``).

The DWA baseline, the route and arcs observations and the residual action mode are built from
these; this layer imports only ``sim``, the maps and the config.
"""
