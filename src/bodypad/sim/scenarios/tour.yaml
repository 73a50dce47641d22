name: tour
description: Every built-in action once, for tests and for looking at the body in the viewer.
steps:
  - {action: idle, duration_s: 1.5}
  - {action: n_pose, duration_s: 1.5}
  - {action: t_pose, duration_s: 2}
  - {action: lean, direction: forward, angle_deg: 25, duration_s: 2}
  - {action: lean, direction: back, angle_deg: 10, duration_s: 2}
  - {action: twist, angle_deg: -35, duration_s: 2}
  - {action: raise_hand, hand: left, duration_s: 1.5}
  - {action: swipe, hand: right, direction: left, duration_s: 1.2}
  - {action: crouch, duration_s: 2}
  - {action: idle, duration_s: 1}
  - {action: jump, height_m: 0.15, duration_s: 2.6}
  - {action: airplane, bank_deg: -20, pitch_deg: 10, duration_s: 2.5, blend_s: 1.0}
  - {action: walk_in_place, duration_s: 3}
  - {action: walk, cadence_spm: 110, turn_deg_s: 20, duration_s: 5}
  - {action: turn, angle_deg: -90, duration_s: 3}
  - {action: idle, duration_s: 1}
  - {action: sit, duration_s: 3, blend_s: 1.2}
  - {action: idle, duration_s: .inf, blend_s: 1.2}
