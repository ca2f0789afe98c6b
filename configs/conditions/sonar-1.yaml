# Condition preset sonar-1: the sonar at severity level 1 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: speckle of 4 looks (Gamma(4, 1/4) intensity), a noise floor of -110 dB referred
# to 1 m before the time-varied gain, no spurious echoes. This level: slightly less averaging of the speckle;
# a fish now and then.
#
# Speckle: Gamma(L, 1/L) intensity with L = 3.0. Many scatterers give exponential intensity (one look, what
# one ping per bearing gets), few or unequal ones heavier tails (K-distributed over stones and gravel, its
# shape varying with incidence). Noise floor: -107.0 dB, 3 dB over the default. Spurious echoes (fish, weed,
# turbulence, wake bubbles, a surface or multipath return): in 0.5 % of the pings, 1 m long at a uniformly
# drawn range, as bright as a rock face (-20 dB); the thesis's detector takes one for an obstacle where a
# shadow follows it (how often, measured: docs/robustness.md).
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [AL] Abraham & Lyons 2002, sonar speckle and K-distributed clutter: scilit.com/publications/e4accc89db672c0047c15ed6e03bada0
#   [EN] electronic navigation text: false echoes of fish, weed, turbulence: siberkitap.com/Cevdet_Kaptan/Electronic_Nav/files/basic-html/page27.html
sonar:
  speckle_looks: 3.0  # L of the Gamma(L, 1/L) speckle on echo intensity
  noise_level: -107.0  # noise floor before the time-varied gain, referred to 1 m [dB]
  spurious_rate: 0.005  # probability that a ping returns a spurious echo
