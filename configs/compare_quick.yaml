# The quick comparison suite of `stratbench compare MY_LAYOUT --suite quick`: the baselines
# the field compares against, one integrand of each smoothness class, dims 2 and 4, in
# seconds. `compare` adds the user's layouts beside the baselines and writes
# leaderboard.md / leaderboard.csv into the results.
name: compare_quick
description: >
  Quick comparison: baseline layouts on a smooth, a discontinuous and a singular integrand in
  2D and 4D, few trials (a first look; the standard suite is the one to quote).
seed: 1
trials: 24
dims: [2, 4]
ns: {min: 64, max: 1024, count: 3}
integrands:
  - name: product_exp
  - name: ball
    radius: 0.45
  - name: singular_product
    alpha: 0.25
layouts:
  - name: independent
  - name: jittered
  - name: latin_hypercube
  - name: sobol
  - name: halton
  - name: lattice
  - name: pmj02
