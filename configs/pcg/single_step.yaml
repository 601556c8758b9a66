# Base pose control graph of the single-step controller (paper IV-A, Fig. 1).
# Roles: swing_* / stance_* joints are bound to the stepping leg when it is chosen; the
# controls c = (theta_s, theta_l) are added to the swing hip's flexion and abduction.
# The swing leg is servoed in the world (SteppingStrategy._swing_targets): swing_hip_flex
# / swing_hip_abd are the thigh's angles from vertical in the heading frame and
# swing_ankle_flex is the sole's pitch from level (negative: toe up).
# lift -> reach keeps the knee bent while the thigh swings forward, so the foot does not
# strike the floor halfway (a lift straight into "place" landed 0.15 m short of the
# capture point); "place" then extends the knee until the foot touches down.
name: single-step
start: lift
states:
  - name: lift
    pose: {swing_hip_flex: 0.6, swing_knee: 1.4, swing_ankle_flex: -0.1}
    until: {time_s: 0.1}
    next: reach
  - name: reach
    pose: {swing_hip_flex: 0.35, swing_knee: 1.0, swing_ankle_flex: -0.1}
    until: {time_s: 0.1}
    next: place
  - name: place
    pose: {swing_hip_flex: 0.35, swing_knee: 0.1, swing_ankle_flex: -0.05}
    until: {swing_contact: true}
    next: null
