# Condition preset navigation-2: dead reckoning at severity level 2 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: a DVL + AHRS navigator drifting 1 % of the distance travelled (RMS), its DVL
# always locked on the seabed. This level: a heading bias near 1 degree (1.75 % of distance); short losses
# over weed.
#
# Drift: 2 % of the distance travelled (RMS; a heading bias and a DVL scale error drawn each episode).
# High-end INS + DVL drift 0.1-0.2 %, DVL + compass under 1 % once the compass is calibrated and up to 5 %
# before; a 1 deg heading bias alone gives 1.75 %. Dropouts: bottom lock lost 2 % of the time, for 3.0 s on
# average (a two-state Markov process). Soft mud, weed, steep slopes, bubbles, fish schools or too little
# altitude break it; without lock the navigator dead-reckons on its last DVL reading. Field dropout durations
# were not found; studies test outages of up to 50 s, and the fractions step up as the RWRL suite's ladder
# does.
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [CT] bottom-track compass error in diver navigation: mcr.lternet.edu/publications/analysis-bottom-track-compass-error-self-contained-acoustic-doppler-diver-navigation
#   [NK] Nortek DVL1000 manual, loss of bottom lock: manualshive.com/en/manual/nortek/dvl-1000-300m/1706076?page=28
#   [PF] Teledyne Pathfinder manual, fish and 3-beam solutions: manualshive.com/ru/manual/teledyne/pathfinder/1080581?page=60
#   [RW] Real-World RL suite's easy/medium/hard ladder: github.com/google-research/realworldrl_suite
navigation:
  drift: 0.02  # RMS position error per distance travelled (0.01 = 1 %)
  dropout_fraction: 0.02  # long-run fraction of the time without bottom lock
  dropout_length: 3.0  # mean length of a dropout [s]
