# A smoke test that runs in seconds: two integrands, two layouts, two dims, four n.
name: quick
description: Smoke test (seconds) of the whole pipeline, from config to report.
seed: 1
trials: 50
dims: [1, 2]
ns: {min: 16, max: 1024, count: 4}
integrands:
  - name: product_exp
  - name: ball
    radius: 0.45
layouts:
  - name: independent
  - name: jittered
