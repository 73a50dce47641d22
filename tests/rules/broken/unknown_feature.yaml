bodypad_profile: 1
rules:
  - name: turn
    analog: {feature: torso.lean_rol_deg, gain: 60}
    do: {mouse: x}
  - name: fire
    when: {feature: right_hand.raise}
    do: {mouse_button: left}
  - name: walk
    when: {feature: walking}
    do: {key: w}
  - name: duck
    when: {feature: 12}
    do: {key: ctrl}
