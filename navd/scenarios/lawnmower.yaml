# Built-in "lawnmower": the fine-detection trial of Liu et al. 2024, section 4 / Figure 8:
# a lawnmower survey, 5.3 km in 4983 s. Ten 500 m legs 32 m apart.
# Parameters not given here take the defaults documented in docs/scenarios.md.
name: lawnmower
description: "Lawnmower, 10 legs of 500 m, 32 m spacing: 5.3 km in ~4983 s (paper section 4, Fig. 8)"
trajectory:
  pattern: lawnmower
  length_m: 510.8
  legs: 10
  spacing_m: 32.0
  heading_deg: 0.0
motion:
  speed_m_s: 1.0741
  hold_start_s: 20.0
depth:
  profile: [[0.0, 0.5], [60.0, 2.0]]
station:
  north_m: 250.0
  east_m: 150.0
  down_m: 0.5
usbl:
  mode: relay
