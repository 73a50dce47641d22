name: calibration
description: >
  The calibration routine: stand, hold the N-pose, hold the T-pose, N-pose again, walk a few steps
  forward (for heading alignment), then stand.
steps:
  - {action: idle, duration_s: 2}
  - {action: n_pose, duration_s: 4, blend_s: 1.0}
  - {action: t_pose, duration_s: 4, blend_s: 1.5}
  - {action: n_pose, duration_s: 3, blend_s: 1.5}
  - {action: walk, cadence_spm: 100, duration_s: 5, blend_s: 0.5}
  - {action: idle, duration_s: .inf, blend_s: 0.8}
