name: walking-around
description: Distractor - walking forward and in curves, turning on the spot, standing in between.
prelude: calibration
steps:
  - {action: idle, duration_s: 2}
  - {action: walk, cadence_spm: 105, duration_s: 8}
  - {action: idle, duration_s: 3}
  - {action: walk, cadence_spm: 110, turn_deg_s: 25, duration_s: 8}
  - {action: idle, duration_s: 3}
  - {action: turn, angle_deg: 90, duration_s: 3}
  - {action: idle, duration_s: 2}
  - {action: turn, angle_deg: -90, duration_s: 3}
  - {action: idle, duration_s: 3}
