bodypad_profile: 1
name: [not, text]
rules:
  - name: fire
    when: {feature: right_hand.height_above_head_m, above: ten, hysteresis: -0.1}
    for_s: fast
    cooldown_s: true
    mode: 3
    do: {mouse_button: left}
  - name: turn
    analog:
      feature: torso.lean_roll_deg
      gain: "60"
      deadzone: -1
      expo: 2
      invert: "yes"
      clamp: [900, -900]
    do: {mouse: x}
  - just a string
