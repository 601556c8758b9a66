# Verification map (paper Fig. 4) of the mixed controller: push force components 50 N
# apart (the paper's spacing) over the bounding box of its domains in the right half-plane
# (policies/domains.json reaches -252..357 N along x and -324 N along y), one ring of
# points beyond, drawn as recovered + / not recovered x with the nested domain outlines:
# `pushlab campaign configs/verify_mixed.yaml --out out/verify` (135 trials).
name: verify-mixed
strategies: [mixed]
variants: [nominal]
pushes:
  - force_grid:
      fx_n: {start: -300, stop: 400, step: 50}
      fy_n: {start: -400, stop: 0, step: 50}
duration_s: 0.2
settle_s: 5.0
seeds: [0]
logging: none
