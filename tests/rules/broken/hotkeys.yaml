bodypad_profile: 1
hotkeys:
  w: {pause: toggle}
  f99: {recenter: true}
  f8: {key: x}
rules:
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
