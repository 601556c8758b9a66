# Pose control graph of the double step's second step (paper IV intro: the trailing foot
# is brought next to the stepping foot), taken once the CoM is over the front foot and
# still. Same roles and world servo as single_step.yaml, but the swing hip follows a path
# for the ankle (pushlab/control/trailing_step.py, foot_path_torques) and only the knee and
# the sole (held level) follow these poses: "lift" is the path's duration with the knee
# bent, "place" unfolds the knee while the path presses the foot down until it touches.
name: trailing-step
start: lift
states:
  - name: lift
    pose: {swing_knee: 1.2, swing_ankle_flex: 0.0}
    until: {time_s: 0.5}
    next: place
  - name: place
    pose: {swing_knee: 0.3, swing_ankle_flex: 0.0}
    until: {swing_contact: true}
    next: null
