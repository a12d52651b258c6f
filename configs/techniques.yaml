# Variance-reduction techniques beside and on top of the layouts: every technique x
# independent, jittered, Sobol' and lattice on the integrands the QMC literature uses for them.
#
# - antithetic: n/2 points of the layout and their reflections 1 - u.
# - cv_same / cv_pilot: the control sum_exp (sum of e^(x_i), exact d (e - 1)), a generic
#   monotone additive control; beta fitted on the trial's own points (O(1/n) bias) or on a
#   pilot of 64 independent points counted in n (unbiased).
# - mis: balance heuristic over the uniform density and power(alpha = -0.5), half the points
#   each, each half stratified by the layout.
# - asian_geometric at d = 8 by its three path constructions (jittered needs M^8 points, so
#   its counts are 256 and 6561 there).
# The report's techniques section gives efficiency = 1 / (variance x seconds) over plain on
# the same layout, and says which combinations compose and why.
name: techniques
description: >
  Plain, antithetic, control variates (beta from the same points or from a pilot) and multiple
  importance sampling, each on independent, jittered, Sobol' and lattice points, on the
  Keister, Sobol' g, Morokoff-Caflisch, Ishigami and geometric Asian option integrands.
seed: 24
trials: 100
ns: {min: 256, max: 4096, count: 3}
integrands:
  - name: keister
    dims: [4]
  - name: sobol_g
    dims: [4]
  - name: morokoff_caflisch
    dims: [4]
  - name: ishigami
    dims: [3]
  - name: asian_geometric
    label: asian_standard
    dims: [8]
  - name: asian_geometric
    label: asian_bridge
    construction: brownian_bridge
    dims: [8]
  - name: asian_geometric
    label: asian_pca
    construction: pca
    dims: [8]
layouts: [independent, jittered, sobol, lattice]
techniques:
  - plain
  - antithetic
  - name: control_variate
    label: cv_same
    function: sum_exp
    beta: same
  - name: control_variate
    label: cv_pilot
    function: sum_exp
    beta: pilot
    pilot: 64
  - name: mis
    warps: [identity, {name: power, alpha: -0.5}]
