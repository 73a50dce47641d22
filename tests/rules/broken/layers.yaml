bodypad_profile: 1
layers: [on_foot, vehicle, on_foot]
rules:
  - name: enter
    layers: on_foot
    when: {feature: left_hand.raised}
    mode: hold
    do: {layer: vehicel}
  - name: drive
    layers: [vehicle, boat]
    when: {feature: gait.walking}
    do: {key: w}
  - name: pause
    when: {feature: right_hand.raised}
    do: {pause: maybe}
