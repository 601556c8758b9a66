# The test suite's recipe (tests/test_dataset.py): three short episodes of the ankle
# strategy, one push that it holds and two that knock it over, each judged for 2.5 s (the
# trial loop records FALL_TAIL_S after a fall; both falls end before the trial would).
name: tiny
description: Three short ankle-strategy episodes (the test suite's dataset).
strategies: [ankle]
pushes:
  - directions_deg: [0]
    impulses_kgms: [10, 40]
  - random:
      count: 1
      directions_deg: [-180, 180]
      impulses_kgms: [40, 60]
      seed: 0
settle_s: 2.5
