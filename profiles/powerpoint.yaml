# Slides (PowerPoint, LibreOffice Impress, Google Slides, PDF viewers), after the paper's §IV-C:
# swipe right -> next slide, swipe left -> previous, both hands up -> blank screen (B). Page Down and
# Page Up are what presentation clickers send, so every slide program understands them.
#
# No accidental advances while talking with the hands:
# - Everyday speech gestures are made in the space in front of the torso between the waist and the
#   shoulders, most of them in its centre (McNeill 1992, "Hand and Mind", University of Chicago
#   Press: the gesture-space diagram). A swipe only counts when the swiping wrist is at least at shoulder
#   height minus 0.15 m, which conversational gestures rarely reach.
# - The hand coming back after a swipe moves the other way; all four swipe rules share one cooldown
#   (cooldown_group: slides) that outlasts that return stroke (a deliberate swipe and its return take
#   well under a second), so a swipe never triggers its opposite.
# - One rule per hand: a rule is stale when any feature it reads is, so the right hand keeps working
#   if the left hand's sensor drops out, and vice versa.
# - Both hands up is a deliberate pose: both wrists 0.1 m above the head centre (Winter's ratios,
#   bodypad.core.skeleton: a straight arm puts the wrist about 0.37 m above it for a 1.75 m body),
#   held for 0.5 s.
bodypad_profile: 1
name: powerpoint
description: Swipe right/left for next/previous slide, both hands up to blank the screen.

hotkeys:
  f9: {pause: toggle}

rules:
  - name: next_right_hand
    when:
      and:
        - {feature: right_hand.swipe_right}
        - {feature: right_hand.height_above_shoulder_m, above: -0.15}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_down}

  - name: next_left_hand
    when:
      and:
        - {feature: left_hand.swipe_right}
        - {feature: left_hand.height_above_shoulder_m, above: -0.15}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_down}

  - name: previous_right_hand
    when:
      and:
        - {feature: right_hand.swipe_left}
        - {feature: right_hand.height_above_shoulder_m, above: -0.15}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_up}

  - name: previous_left_hand
    when:
      and:
        - {feature: left_hand.swipe_left}
        - {feature: left_hand.height_above_shoulder_m, above: -0.15}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_up}

  - name: blank
    description: Both hands up for half a second blanks (or un-blanks) the screen.
    when:
      and:
        - {feature: left_hand.height_above_head_m, above: 0.1, hysteresis: 0.08}
        - {feature: right_hand.height_above_head_m, above: 0.1, hysteresis: 0.08}
    for_s: 0.5
    cooldown_s: 1.0
    cooldown_group: slides
    mode: tap
    do: {key: b}
