name: flight-short
description: >
  A few seconds for the flight profile (no calibration prelude): bank right, pitch, raise the left
  hand (button A), stand. Short, for the emulated uinput VM (tests/support/flight_run.py).
steps:
  - {action: idle, duration_s: 0.2}
  - {action: airplane, bank_deg: 25, duration_s: 1.0, blend_s: 0.4}
  - {action: airplane, pitch_deg: -15, duration_s: 0.8, blend_s: 0.4}
  - {action: idle, duration_s: 0.3, blend_s: 0.3}
  - {action: raise_hand, hand: left, duration_s: 0.8, blend_s: 0.3}
  - {action: idle, duration_s: .inf, blend_s: 0.3}
