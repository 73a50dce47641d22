name: idle-sway
description: Distractor - standing quietly with natural (and doubled) postural sway for a minute.
prelude: calibration
steps:
  - {action: idle, duration_s: 30}
  - {action: idle, sway: 2.0, duration_s: 30, blend_s: 2.0}
