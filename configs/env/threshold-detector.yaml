# The threshold-and-group extraction used on real Miniking/Micron data (Mallios et al.) instead of
# the thesis's peak-followed-by-shadow rule: it also reports echoes that merge into seabed clutter.
detector:
  type: threshold
  threshold: 110
  gap_bins: 3
