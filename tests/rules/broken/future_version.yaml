bodypad_profile: 2
rules:
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
