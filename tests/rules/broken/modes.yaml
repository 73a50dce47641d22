bodypad_profile: 1
rules:
  - name: autofire
    when: {feature: right_hand.raised}
    mode: repeat
    do: {mouse_button: left}
  - name: held
    when: {feature: left_hand.raised}
    mode: hold
    repeat_s: 0.2
    do: {key: e}
  - name: typo
    when: {feature: gait.walking}
    mode: hodl
    do: {key: w}
  - name: both
    when: {feature: gait.walking}
    analog: {feature: torso.lean_roll_deg, gain: 1}
    do: {key: w}
  - name: band
    when: {feature: torso.lean_roll_deg, above: 10, below: 5}
    do: {key: q}
  - name: recenter
    when: {feature: hands.distance_m, below: 0.1}
    mode: toggle
    do: {recenter: true}
