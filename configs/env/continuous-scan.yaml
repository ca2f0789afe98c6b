# Full 360° continuous scan at the Miniking's medium step (0.9°, 400 beams a turn) over 30 m with
# 300 bins of 0.1 m (the libminiking defaults): 17.7 s a revolution.
sonar:
  scan: continuous
  step: 0.9
  range: 30.0
  bins: 300
