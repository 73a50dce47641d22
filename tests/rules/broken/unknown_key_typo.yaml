bodypad_profile: 1
rules:
  - name: fire
    when: {feature: right_hand.height_above_head_m, abvoe: 0.1}
    do: {mouse_button: left}
    cooldwon_s: 0.5
