name: fps-demo
description: >
  For the first-person-shooter profile (paper Fig. 11): march on the spot to walk (then faster, to
  sprint), lean the chest left and right to turn, raise the right hand to fire, crouch and jump;
  then stand.
prelude: calibration
steps:
  - {action: idle, duration_s: 3}
  - {action: walk_in_place, cadence_spm: 110, duration_s: 6}
  - {action: idle, duration_s: 2}
  - {action: lean, direction: left, angle_deg: 20, duration_s: 2.5}
  - {action: idle, duration_s: 1.5}
  - {action: lean, direction: right, angle_deg: 20, duration_s: 2.5}
  - {action: idle, duration_s: 1.5}
  - {action: raise_hand, hand: right, duration_s: 1.5, blend_s: 0.45}
  - {action: idle, duration_s: 1.5, blend_s: 0.3}
  - {action: raise_hand, hand: right, duration_s: 1.2, blend_s: 0.4}
  - {action: idle, duration_s: 1.5, blend_s: 0.3}
  - {action: walk_in_place, cadence_spm: 150, step_height_m: 0.18, duration_s: 4}
  - {action: lean, direction: left, angle_deg: 15, duration_s: 2}
  - {action: idle, duration_s: 1.5}
  - {action: crouch, knee_deg: 90, duration_s: 2, blend_s: 0.6}
  - {action: idle, duration_s: 1.5, blend_s: 0.6}
  - {action: jump, height_m: 0.2, duration_s: 2.8}
  - {action: idle, duration_s: .inf}
