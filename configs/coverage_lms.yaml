# Where Student-t error bars fail on a smooth integrand: the heavy-tailed linear matrix
# scramble. The cells of heavy_tails (exp(x) in 1D, N = 2^10 ... 2^14: LMS, Owen's nested
# scramble, its fast variant, jittered), with 6000 trials each cut into blocks of R = 5, 10
# and 30 replicates. A rare linear scramble moves the whole set like a shifted grid: most
# blocks miss those trials, so their spread s is too small and their interval too narrow.
name: coverage_lms
description: >
  Coverage of 95% Student-t intervals from R = 5, 10, 30 replicates of the heavy_tails cells
  (exp(x) in 1D; linear matrix scramble, nested scrambles, jittered), 6000 trials per cell.
seed: 1
trials: 6000
dims: [1]
ns: [1024, 2048, 4096, 8192, 16384]
confidence: 0.95
coverage:
  replicates: [5, 10, 30]
  level: 0.95
integrands:
  - name: product_exp
layouts:
  - name: sobol
    label: lms
    scramble: lms
  - name: sobol
    label: owen
    scramble: owen
  - name: sobol
    label: fast_owen
    scramble: fast_owen
  - name: jittered
