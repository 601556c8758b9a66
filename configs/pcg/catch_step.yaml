# Pose control graph of the double step's catch (pushlab/control/catch_step.py): the
# second step taken at the first touchdown when the capture point already lies outside
# both feet. As trailing_step.yaml (the swing hip follows the ankle's path, the knee and
# the level sole follow these poses), with a shorter path: the body is falling while the
# foot swings, and a 0.5 s path lands it short of the capture point.
name: catch-step
start: lift
states:
  - name: lift
    pose: {swing_knee: 1.2, swing_ankle_flex: 0.0}
    until: {time_s: 0.35}
    next: place
  - name: place
    pose: {swing_knee: 0.3, swing_ankle_flex: 0.0}
    until: {swing_contact: true}
    next: null
