name: flight-demo
description: >
  For the flight-simulator profile: arms out like wings, bank right and left, pitch the nose up
  and down with the upper body, twist to yaw, raise the left hand (button A), both hands up
  (pause), then stand.
prelude: calibration
steps:
  - {action: idle, duration_s: 2}
  - {action: airplane, duration_s: 3, blend_s: 1.0}
  - {action: airplane, bank_deg: 25, duration_s: 3, blend_s: 1.0}
  - {action: airplane, bank_deg: -25, duration_s: 3, blend_s: 1.5}
  - {action: airplane, duration_s: 2, blend_s: 1.0}
  - {action: airplane, pitch_deg: 15, duration_s: 3, blend_s: 1.0}
  - {action: airplane, pitch_deg: -20, duration_s: 3, blend_s: 1.5}
  - {action: airplane, bank_deg: 20, pitch_deg: -10, duration_s: 3, blend_s: 1.0}
  - {action: airplane, duration_s: 2, blend_s: 1.0}
  - {action: idle, duration_s: 1.5, blend_s: 1.0}
  - {action: twist, angle_deg: 30, duration_s: 2.5, blend_s: 0.8}
  - {action: twist, angle_deg: -30, duration_s: 2.5, blend_s: 1.2}
  - {action: idle, duration_s: 1.5, blend_s: 0.8}
  - {action: raise_hand, hand: left, duration_s: 1.5, blend_s: 0.5}
  - {action: idle, duration_s: 1.5, blend_s: 0.5}
  - {action: raise_hand, hand: both, duration_s: 2.5, blend_s: 0.6}
  - {action: idle, duration_s: .inf, blend_s: 0.6}
