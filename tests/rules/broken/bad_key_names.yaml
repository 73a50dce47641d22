bodypad_profile: 1
rules:
  - name: jump
    when: {feature: body.airborne}
    do: {key: spce}
  - name: fire
    when: {feature: right_hand.raised}
    do: {mouse_button: lefft}
  - name: menu
    when: {feature: left_hand.raised}
    do: {gamepad_button: strat}
  - name: steer
    analog: {feature: torso.lean_roll_deg, gain: 0.05}
    do: {gamepad_axis: leftx}
  - name: click
    when: {feature: gait.walking}
    do: {key: mouse_left}
  - name: yes_key
    when: {feature: body.airborne}
    do: {key: no}
