name: still
description: Standing quietly with natural postural sway, for as long as the stream runs (the default body).
steps:
  - {action: idle, duration_s: .inf}
