# Base pose control graph of the single-step controller (paper IV-A, Fig. 1).
# Roles: swing_* / stance_* joints are bound to the stepping leg when it is chosen; the
# controls c = (theta_s, theta_l) are added to the swing hip's flexion and abduction.
name: single-step
start: lift
states:
  - name: lift
    pose: {swing_hip_flex: 0.6, swing_knee: 1.0, swing_ankle_flex: -0.3}
    until: {time_s: 0.12}
    next: place
  - name: place
    pose: {swing_hip_flex: 0.4, swing_knee: 0.1, swing_ankle_flex: -0.25}
    until: {swing_contact: true}
    next: null
