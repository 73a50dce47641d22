name: slides-demo
description: >
  For the presentation profile: swipe the right hand left (next slide) and right (previous),
  a left-hand swipe, both hands up; then stand.
prelude: calibration
steps:
  - {action: idle, duration_s: 2}
  - {action: swipe, hand: right, direction: left, duration_s: 1.2, blend_s: 0.4}
  - {action: idle, duration_s: 1.5, blend_s: 0.4}
  - {action: swipe, hand: right, direction: left, duration_s: 1.2, blend_s: 0.4}
  - {action: idle, duration_s: 1.5, blend_s: 0.4}
  - {action: swipe, hand: right, direction: right, duration_s: 1.2, blend_s: 0.4}
  - {action: idle, duration_s: 1.5, blend_s: 0.4}
  - {action: swipe, hand: left, direction: right, duration_s: 1.2, blend_s: 0.4}
  - {action: idle, duration_s: 1.5, blend_s: 0.4}
  - {action: raise_hand, hand: both, duration_s: 2}
  - {action: idle, duration_s: .inf}
