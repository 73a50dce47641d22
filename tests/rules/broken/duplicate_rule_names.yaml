bodypad_profile: 1
rules:
  - name: fire
    when: {feature: right_hand.raised}
    do: {mouse_button: left}
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
  - name: fire
    when: {feature: left_hand.raised}
    do: {mouse_button: right}
  - name: "fire gun"
    when: {feature: left_hand.raised}
    do: {key: f}
