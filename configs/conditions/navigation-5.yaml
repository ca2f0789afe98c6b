# Condition preset navigation-5: dead reckoning at severity level 5 of 5
# (sparus_gym.conditions; docs/robustness.md has the levels table).
#
# Level 0, the env's default: a DVL + AHRS navigator drifting 1 % of the distance travelled (RMS), its DVL
# always locked on the seabed. This level: the worst DVL + compass navigation reported (5 % of distance);
# outages as long as studies test (50 s).
#
# Drift: 5 % of the distance travelled (RMS; a heading bias and a DVL scale error drawn each episode).
# High-end INS + DVL drift 0.1-0.2 %, DVL + compass under 1 % once the compass is calibrated and up to 5 %
# before; a 1 deg heading bias alone gives 1.75 %. Dropouts: bottom lock lost 20 % of the time, for 50.0 s on
# average (a two-state Markov process). Soft mud, weed, steep slopes, bubbles, fish schools or too little
# altitude break it; without lock the navigator dead-reckons on its last DVL reading. Field dropout durations
# were not found; studies test outages of up to 50 s, and the fractions step up as the RWRL suite's ladder
# does.
# Sources (keys of shared/reference/robustness-conditions.md, section 7):
#   [CT] bottom-track compass error in diver navigation: mcr.lternet.edu/publications/analysis-bottom-track-compass-error-self-contained-acoustic-doppler-diver-navigation
#   [NK] Nortek DVL1000 manual, loss of bottom lock: manualshive.com/en/manual/nortek/dvl-1000-300m/1706076?page=28
#   [WL] Water Linked DVL A50 docs, dead reckoning without lock: waterlinked.github.io/docs/dvl/dvl-a50/
#   [OUT] DVL outage studies, outages up to 50 s: arxiv.org/html/2504.07697v1
#   [RW] Real-World RL suite's easy/medium/hard ladder: github.com/google-research/realworldrl_suite
navigation:
  drift: 0.05  # RMS position error per distance travelled (0.01 = 1 %)
  dropout_fraction: 0.2  # long-run fraction of the time without bottom lock
  dropout_length: 50.0  # mean length of a dropout [s]
