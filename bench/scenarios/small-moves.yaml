name: small-moves
description: >
  Distractor - the closest the simulator has to talking with the hands and looking around: small
  torso twists and leans, the arms half out in front and back, standing in between.
prelude: calibration
steps:
  - {action: idle, duration_s: 2}
  - {action: twist, angle_deg: 15, duration_s: 2, blend_s: 0.8}
  - {action: twist, angle_deg: -15, duration_s: 2, blend_s: 1.0}
  - {action: idle, duration_s: 2, blend_s: 0.8}
  - {action: lean, direction: forward, angle_deg: 8, duration_s: 2, blend_s: 0.8}
  - {action: idle, duration_s: 2, blend_s: 0.8}
  - {action: lean, direction: left, angle_deg: 3, duration_s: 2, blend_s: 0.8}
  - {action: lean, direction: right, angle_deg: 3, duration_s: 2, blend_s: 0.8}
  - {action: idle, duration_s: 2, blend_s: 0.8}
  - {action: n_pose, duration_s: 2, blend_s: 0.8}
  - {action: idle, duration_s: 3, blend_s: 0.8}
