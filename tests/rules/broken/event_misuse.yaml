bodypad_profile: 1
rules:
  - name: next
    when: {feature: right_hand.swipe_right}
    mode: hold
    do: {key: page_down}
  - name: never
    when:
      not: {feature: left_hand.swipe_left}
    do: {key: page_up}
  - name: slow
    when: {feature: right_hand.swipe_left}
    for_s: 0.2
    do: {key: page_up}
  - name: raised_value
    when: {feature: right_hand.raised, above: 0.5}
    do: {key: r}
