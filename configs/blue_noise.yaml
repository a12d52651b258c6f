# Optimized blue-noise sets beside dart throwing, stratification and a scrambled net: sliced
# optimal transport (Paulin et al. 2020) and Gaussian blue noise (Ahmed, Ren and Wonka 2022)
# against Poisson disk (relative radius 0.75), jittered and Owen-scrambled Sobol' points, in
# power spectrum, centered discrepancy and variance slope on the shipped smooth
# (product_exp) and discontinuous (ball) 2D integrands. The report's spectra figure shows each
# layout's mean periodogram of 64 sets of 256 points. Neither optimized set has a proven
# rate (their cells show no expected slope); docs/blue-noise.md compares with the papers.
name: blue_noise
description: >
  Sliced optimal transport and Gaussian blue noise sets against Poisson disk, jittered and
  scrambled Sobol' points: power spectra, centered discrepancy and variance slopes in 2D.
seed: 25
trials: 32
dims: [2]
ns: {min: 16, max: 128, count: 4}   # rounded per layout (jittered: squares, sobol: powers of 2)
quality: [centered]
integrands:
  - name: product_exp
  - name: ball
    radius: 0.45
layouts:
  - name: sliced_ot
  - name: gaussian_blue_noise
    iterations: 32         # the 2D energy is flat after 16 steps (docs/blue-noise.md)
  - name: poisson_disk
    radius: 0.75
  - name: jittered
  - name: sobol
    label: sobol_owen
    scramble: owen
