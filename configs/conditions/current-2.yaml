# Condition preset current-2: the current at severity level 2 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: the map's current (the currents family's 0.3-0.6 m/s), else 0.1 m/s in a random
# direction, varying by 0.02 m/s and 10 deg (standard deviations) over 120 s, not veering. This level: a
# harbour in a wind- or season-driven flow.
#
# Mean speed: the map's plus 0.1 m/s, 0.20 m/s on maps without a current of their own and 0.40-0.70 m/s on
# currents maps, so a currents map stays harder than a rock field at every level (the vehicle's top surge
# set-point is 1.0 m/s, COLA2 missions cruise at 0.5 m/s). Variation: first-order Gauss-Markov speed and
# direction (UUV Simulator's model), standard deviations 0.06 m/s (30 % of 0.20 m/s) and 20.0 deg, correlation
# time 30.0 s (tidal turbulence: intensity 50-10 %, 0.1-0.6 m/s, direction swings of 20-90 deg, periods of
# 4-10 s). Veer: the mean direction turns 4.0 deg/min (13 deg over a 200 s crossing), clockwise or
# counter-clockwise as drawn each episode; a tidal stream turns about 0.5 deg/min in open water and reverses
# within an hour near slack water in a channel (3 deg/min), and a vehicle crossing a shear zone or an eddy of
# 100 m radius at 0.5 m/s sees it turn about 17 deg/min.
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [BCN] Port de Barcelona, currents: portdebarcelona.cat/en/web/el-port/101
#   [WLG] Wellington Harbour currents and shear zones: scilit.net/publications/7b5ee93dce1d545bc00683308b63020a
#   [KH] tidal-flow turbulence at 0.2-0.9 m/s: ksft.or.kr/journal/article.php?code=16823
#   [MSP] shared/reference/msis-sparus-physics.md: UUV Simulator's Gauss-Markov current; COLA2's 0.5 m/s mission surge
current:
  extra_speed: 0.1  # added to the mean speed [m/s]
  speed_sigma: 0.06  # stationary standard deviation of the speed [m/s]
  direction_sigma: 20.0  # and of the direction [deg]
  time_constant: 30.0  # correlation time of both [s]
  veer_rate: 4.0  # steady turn of the mean direction [deg/min]
