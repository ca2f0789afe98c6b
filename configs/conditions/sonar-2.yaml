# Condition preset sonar-2: the sonar at severity level 2 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: speckle of 4 looks (Gamma(4, 1/4) intensity), a noise floor of -110 dB referred
# to 1 m before the time-varied gain, no spurious echoes. This level: speckle of two looks; noise 6 dB up
# (traffic, own thrusters).
#
# Speckle: Gamma(L, 1/L) intensity with L = 2.0. Many scatterers give exponential intensity (one look, what
# one ping per bearing gets), few or unequal ones heavier tails (K-distributed over stones and gravel, its
# shape varying with incidence). Noise floor: -104.0 dB, 6 dB over the default. Spurious echoes (fish, weed,
# turbulence, wake bubbles, a surface or multipath return): in 1 % of the pings, 1 m long at a uniformly drawn
# range, as bright as a rock face (-20 dB); the thesis's detector takes one for an obstacle where a shadow
# follows it (how often, measured: docs/robustness.md).
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [AL] Abraham & Lyons 2002, sonar speckle and K-distributed clutter: scilit.com/publications/e4accc89db672c0047c15ed6e03bada0
#   [EN] electronic navigation text: false echoes of fish, weed, turbulence: siberkitap.com/Cevdet_Kaptan/Electronic_Nav/files/basic-html/page27.html
#   [M3] Kongsberg M3 sonar manual: wake bubbles, interference: mesotech.online/m3_sonar
sonar:
  speckle_looks: 2.0  # L of the Gamma(L, 1/L) speckle on echo intensity
  noise_level: -104.0  # noise floor before the time-varied gain, referred to 1 m [dB]
  spurious_rate: 0.01  # probability that a ping returns a spurious echo
