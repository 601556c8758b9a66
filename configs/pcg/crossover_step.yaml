# Pose control graph of the crossover step (pushlab/control/crossover_step.py): the far
# foot crosses in front of the stance foot. As catch_step.yaml (the swing hip follows the
# ankle's 0.35 s path, the knee and the level sole follow these poses), except that the
# knee unfolds before the path ends ("reach", the path's last 0.05 s). With the knee still
# bent 1.2 rad when the path ends, the foot is 0.14 m above the floor then and lands
# 0.085 s later, while the capture point runs on outward (at 67 kg m/s it landed at
# 0.835 s; unfolded, at 68 it lands at 0.805 s). Unfolding 0.13 s before the end sets
# the foot down early and short; of 0.03 to 0.09 s, 0.05 s recovered the most of the
# pushes measured (README "Stepping").
name: crossover-step
start: lift
states:
  - name: lift
    pose: {swing_knee: 1.2, swing_ankle_flex: 0.0}
    until: {time_s: 0.30}
    next: reach
  - name: reach
    pose: {swing_knee: 0.3, swing_ankle_flex: 0.0}
    until: {time_s: 0.05}
    next: place
  - name: place
    pose: {swing_knee: 0.3, swing_ankle_flex: 0.0}
    until: {swing_contact: true}
    next: null
