# Pose control graph of the multi-step controller's walk (paper IV-C, after Laszlo, van de
# Panne & Fiume 1996; pushlab/control/multi_step.py). One swing, cyclic: "place" ends on
# the swing foot's contact and is marked mirror, so "lift" follows with the legs swapped
# (IV-A: P_2 goes to P_3, the symmetric counterpart of P_1, on swing-foot contact) and the
# number of steps is decided online. The swing poses are single_step.yaml's, servoed in
# the world the same way, the controls c = (theta_s, theta_l) added to the swing hip
# (set every physics step from where the foot is to land); the stance knee is held
# nearly straight, so the body vaults over the stance leg instead of sinking on it.
name: walk
start: lift
states:
  - name: lift
    pose: {swing_hip_flex: 0.6, swing_knee: 1.4, swing_ankle_flex: -0.1, stance_knee: 0.1}
    until: {time_s: 0.1}
    next: reach
  - name: reach
    pose: {swing_hip_flex: 0.35, swing_knee: 1.0, swing_ankle_flex: -0.1, stance_knee: 0.1}
    until: {time_s: 0.1}
    next: place
  - name: place
    pose: {swing_hip_flex: 0.35, swing_knee: 0.1, swing_ankle_flex: -0.05, stance_knee: 0.1}
    until: {swing_contact: true}
    next: lift
    mirror: true
