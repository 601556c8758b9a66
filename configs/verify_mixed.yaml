# Verification map (paper Fig. 4) of the mixed controller: a grid of push force components
# over the right half-plane, drawn as recovered + / not recovered x with the nested domain
# outlines of policies/domains.json. 100 N apart here (the paper: 50 N) to stay near
# 10 minutes on 2 cores: `pushlab campaign configs/verify_mixed.yaml --out out/verify`.
name: verify-mixed
strategies: [mixed]
variants: [nominal]
pushes:
  - force_grid:
      fx_n: {start: -300, stop: 300, step: 100}
      fy_n: {start: -300, stop: 0, step: 100}
duration_s: 0.2
settle_s: 5.0
seeds: [0]
logging: none
