# Table I (paper VI): the max push of a strategy forward, sideways and backward, beside
# the paper's rows: `pushlab table1` (or `pushlab table1 --config configs/table1.yaml`).
# Directions follow docs/design.md: 0 pushes toward +x (forward), -90 toward the body's right.
strategy: mixed
variant: nominal
directions_deg: {forward: 0, sideways: -90, backward: 180}
tol_kgms: 1.0
grid_kgms: 1.0
