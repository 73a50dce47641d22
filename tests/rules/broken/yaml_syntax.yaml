bodypad_profile: 1
rules:
  - name: walk
    when: {feature: gait.walking
    do: {key: w}
