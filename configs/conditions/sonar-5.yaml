# Condition preset sonar-5: the sonar at severity level 5 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: speckle of 4 looks (Gamma(4, 1/4) intensity), a noise floor of -110 dB referred
# to 1 m before the time-varied gain, no spurious echoes. This level: the heaviest clutter (K-distributed,
# shape 1); noise 20 dB up; a spurious echo in one ping of eight.
#
# Speckle: Gamma(L, 1/L) intensity with L = 0.33, about the variance (3) of K-distributed intensity of shape
# 1. Many scatterers give exponential intensity (one look, what one ping per bearing gets), few or unequal
# ones heavier tails (K-distributed over stones and gravel, its shape varying with incidence). Noise floor:
# -90.0 dB, 20 dB over the default. Spurious echoes (fish, weed, turbulence, wake bubbles, a surface or
# multipath return): in 12 % of the pings, 1 m long at a uniformly drawn range, as bright as a rock face
# (-20 dB); the thesis's detector takes one for an obstacle where a shadow follows it (how often, measured:
# docs/robustness.md).
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [AL] Abraham & Lyons 2002, sonar speckle and K-distributed clutter: scilit.com/publications/e4accc89db672c0047c15ed6e03bada0
#   [LC] K shape against incidence: archimer.ifremer.fr/doc/00000/2599
#   [TR] bubble and wake shadows over 20 dB: acnpsearch.tweb-dev.unibo.it/singlejournalindex/55679845
#   [EN] electronic navigation text: false echoes of fish, weed, turbulence: siberkitap.com/Cevdet_Kaptan/Electronic_Nav/files/basic-html/page27.html
#   [M3] Kongsberg M3 sonar manual: wake bubbles, interference: mesotech.online/m3_sonar
#   [KR] Kraken Robotics, multipath near piers: krakenrobotics.com/faq-items/multipath/
sonar:
  speckle_looks: 0.33  # L of the Gamma(L, 1/L) speckle on echo intensity
  noise_level: -90.0  # noise floor before the time-varied gain, referred to 1 m [dB]
  spurious_rate: 0.12  # probability that a ping returns a spurious echo
