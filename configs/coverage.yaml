# Do the error bars hold? Student-t intervals from R randomized replicates, and how often they
# cover the exact integral, per layout, integrand class, n and R.
#
# Each cell's trials are cut into blocks of R consecutive trials (R = 5, 10, 30); each block's
# 95% Student-t interval is scored against the exact value. 6000 trials give 1200, 600 and
# 200 blocks: a binomial standard error of about 0.006, 0.009 and 0.015 at 95% (the run takes
# about five minutes on two cores).
# Integrands: smooth (Genz Gaussian), kink (Genz continuous), jump (Genz discontinuous),
# a singular product of finite variance (alpha 0.3 per axis) and one of infinite variance
# (alpha 0.7: h is not square-integrable, so no interval from a variance estimate is valid).
name: coverage
description: >
  Coverage of 95% Student-t intervals from R = 5, 10, 30 randomized replicates, for eight
  layouts on smooth, kinked, discontinuous and singular integrands in 2D, n = 64, 256, 1024,
  6000 trials per cell.
seed: 23
trials: 6000
dims: [2]
ns: [64, 256, 1024]
confidence: 0.95
coverage:
  replicates: [5, 10, 30]
  level: 0.95
  interval: t
integrands:
  - name: genz_gaussian
    label: smooth
  - name: genz_continuous
    label: kink
  - name: genz_discontinuous
    label: discontinuous
  - name: singular_product
    label: singular_finite
    alpha: 0.3
  - name: singular_product
    label: singular_infinite
    alpha: 0.7
layouts:
  - name: independent
  - name: jittered
  - name: latin_hypercube
  - name: sobol
    label: sobol_lms
    scramble: lms
  - name: sobol
    label: sobol_owen
    scramble: owen
  - name: halton
  - name: lattice
  - name: pmj02
