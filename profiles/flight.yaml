# Flight simulator, after the paper's §IV-C (Fig. 11b): "We used upper body's posture to control the
# plane's fly state." The body flies a virtual gamepad (Xbox 360 layout, bodypad.outputs.layout):
# lean roll -> aileron (left stick x), lean pitch -> elevator (left stick y), twist -> rudder (right
# stick x), right hand height -> throttle (right trigger). Map those axes in the simulator.
#
# Sizes come from typical human motion (to be tuned on the simulator):
# - Active trunk range of motion (AAOS, "Joint Motion: Method of Measuring and Recording", 1965):
#   lateral flexion 35 deg, flexion 80 deg, extension 25 deg, rotation 45 deg. Full deflection is set
#   well inside those so it is reached without strain: roll 25 deg, pitch 18 deg (the backward lean
#   that pulls the nose up is the shortest range), twist 22 deg.
# - Quiet standing sways the body by well under a degree (Winter 1995, Gait & Posture 3:193-214);
#   breathing and talking add a little more: 3-4 deg deadzones hold the plane steady at rest.
# - Hand height from Winter's segment ratios (bodypad.core.skeleton; body height H = 1.75 m): the
#   arm (0.332 H) hangs with the wrist 0.58 m below the shoulder and reaches 0.58 m above it.
#   Throttle runs from idle with the hand at hip height (0.45 m below the shoulder) to full with the
#   hand a little above the shoulder (+0.25 m), a comfortable 0.7 m of travel.
bodypad_profile: 1
name: flight
description: Fly with the upper body on a virtual gamepad; left hand up for the button A.

hotkeys:
  f8: {recenter: true}
  f9: {pause: toggle}

rules:
  - name: aileron
    description: Lean right to roll right; full stick at 25 deg.
    analog:
      feature: torso.lean_roll_deg
      deadzone: 3
      gain: 0.04545     # 1 / (25 - 3): full deflection at 25 deg
      expo: 0.2
    do: {gamepad_axis: left_x}

  - name: elevator
    description: Lean forward to push the nose down, back to pull it up; full stick at 18 deg.
    analog:
      feature: torso.lean_pitch_deg
      deadzone: 4
      gain: 0.07143     # 1 / (18 - 4); stick y +1 = pushed away = nose down
      expo: 0.2
    do: {gamepad_axis: left_y}

  - name: rudder
    description: Twist the chest right for right rudder; full at 22 deg.
    analog:
      feature: torso.twist_deg
      deadzone: 4
      gain: 0.05556     # 1 / (22 - 4)
      invert: true      # the twist is positive to the left; stick x +1 is right
    do: {gamepad_axis: right_x}

  - name: throttle
    description: Raise the right hand to open the throttle; hip height is idle, above the shoulder full.
    analog:
      feature: right_hand.height_above_shoulder_m
      center: -0.45     # hand at the hip: idle
      gain: 1.4286      # 1 / 0.7 m of travel
      rate_limit: 1.0   # at most idle-to-full in one second
    do: {gamepad_axis: rt}

  - name: button_a
    description: Left hand up above the head alone presses A (bind it to flaps, gear or fire); both hands
      up is the pause gesture, not A.
    when:
      and:
        - {feature: left_hand.height_above_head_m, above: 0.15, hysteresis: 0.1}
        - not: {feature: right_hand.height_above_head_m, above: 0.05}
    for_s: 0.05
    mode: tap
    cooldown_s: 0.5
    do: {gamepad_button: a}

  - name: pause
    description: Both hands up above the head for 1.5 s pauses or resumes.
    when:
      and:
        - {feature: left_hand.height_above_head_m, above: 0.15, hysteresis: 0.1}
        - {feature: right_hand.height_above_head_m, above: 0.15, hysteresis: 0.1}
    for_s: 1.5
    do: {pause: toggle}
