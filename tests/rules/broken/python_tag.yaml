bodypad_profile: 1
rules:
  - name: evil
    when: !!python/object/apply:os.system ["echo pwned"]
    do: {key: w}
