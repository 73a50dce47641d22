name: incomplete
rules:
  - when: {feature: gait.walking}
    do: {key: w}
  - name: fire
    when: {feature: right_hand.raised}
  - name: turn
    analog: {deadzone: 5}
    do: {mouse: x}
  - name: nothing
    do: {key: e}
  - name: lean
    when: {feature: torso.lean_roll_deg}
    do: {key: e}
