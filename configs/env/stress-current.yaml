# A strong, veering cross-current: 0.6 m/s (60 % of the top surge set-point), direction drawn per
# episode, with a slow Gauss-Markov variation of ±0.1 m/s and ±20°.
current:
  speed: 0.6
  speed_sigma: 0.1
  direction_sigma: 20.0
  time_constant: 60.0
