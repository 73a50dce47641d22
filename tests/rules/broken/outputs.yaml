bodypad_profile: 1
output: pynupt
rules:
  - name: walk
    output: gamepad
    when: {feature: gait.walking}
    do: {key: w}
  - name: steer
    output: pynput
    analog: {feature: torso.lean_roll_deg, gain: 0.05}
    do: {gamepad_axis: left_x}
  - name: look
    output: gamepad
    analog: {feature: head.yaw_deg, gain: 10}
    do: {mouse: x}
  - name: turn
    output: uinput
    analog: {feature: torso.lean_roll_deg, gain: 10}
    do: {mouse: x}
  - name: pitch
    analog: {feature: torso.lean_pitch_deg, gain: 10}
    do: {mouse: y}
