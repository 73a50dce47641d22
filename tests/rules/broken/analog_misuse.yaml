bodypad_profile: 1
rules:
  - name: raised_axis
    analog: {feature: right_hand.raised, gain: 1}
    do: {gamepad_axis: left_x}
  - name: look
    analog: {feature: head.yaw_deg, gain: 30, expo: 0.5}
    do: {mouse: x}
  - name: throttle
    analog: {feature: right_hand.height_above_shoulder_m, gain: 2, clamp: 1}
    do: {gamepad_axis: rt}
  - name: mixed
    analog: {feature: torso.lean_pitch_deg, gain: 1}
    do: {key: w}
  - name: roll
    analog: {feature: torso.lean_roll_deg, gain: 0.05}
    do: {gamepad_axis: left_x}
  - name: roll_again
    analog: {feature: torso.twist_deg, gain: 0.05}
    do: {gamepad_axis: lx}
