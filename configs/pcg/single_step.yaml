# Base pose control graph of the single-step controller (paper IV-A, Fig. 1).
# Roles: swing_* / stance_* joints are bound to the stepping leg when it is chosen; the
# controls c = (theta_s, theta_l) are added to the swing hip's flexion and abduction.
name: single-step
start: lift
states:
  - name: lift
    pose: {swing_hip_flex: 0.45, swing_knee: 0.9, swing_ankle_flex: -0.25}
    until: {time_s: 0.2}
    next: place
  - name: place
    pose: {swing_hip_flex: 0.3, swing_knee: 0.15, swing_ankle_flex: -0.15}
    until: {swing_contact: true}
    next: null
