# The standard comparison suite of `stratbench compare MY_LAYOUT` (the default): the baselines
# the field compares against, one integrand of each smoothness class (smooth, discontinuous,
# singular), dims 2, 4 and 8, n from 64 to 16384. `compare` adds the user's layouts beside
# the baselines and writes leaderboard.md / leaderboard.csv into the results.
name: compare_standard
description: >
  Standard comparison: baseline layouts (independent, jittered, Latin hypercube, Sobol',
  Halton, a lattice, pmj02) on a smooth, a discontinuous and a singular integrand in 2D, 4D
  and 8D.
seed: 1
trials: 100
dims: [2, 4, 8]
ns: {min: 64, max: 16384, count: 5}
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
