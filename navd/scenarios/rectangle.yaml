# Built-in "rectangle": the routine-inspection trial of Liu et al. 2024, section 4 / Figure 7:
# a rectangular track, 3.2 km in 2848 s. Two laps of a 500 m x 300 m rectangle.
# Parameters not given here take the defaults documented in docs/scenarios.md.
name: rectangle
description: "Rectangle, 2 laps of 500 m x 300 m: 3.2 km in ~2848 s (paper section 4, Fig. 7)"
trajectory:
  pattern: rectangle
  length_m: 505.8
  width_m: 304.2
  laps: 2
  heading_deg: 20.0
  start_north_m: 0.0
  start_east_m: 0.0
motion:
  speed_m_s: 1.1423
  hold_start_s: 20.0
depth:
  profile: [[0.0, 0.5], [60.0, 2.0]]
station:
  north_m: -40.0
  east_m: 120.0
  down_m: 0.5
usbl:
  mode: relay
