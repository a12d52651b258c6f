# Stratification x importance sampling: stratify the uniforms, then warp (the last section of
# the CGAFaq entry on stratified sampling). Each integrand names the warps that fit it.
#
# - genz_gaussian (a = 5, a peak at the centre) with the uniform density and a truncated
#   normal near its shape: importance sampling lowers the constant, the smooth warp keeps
#   jittered sampling's -(1 + 2/d).
# - singular_product with alpha = 0.25 (finite variance) and alpha = 0.5 (infinite variance
#   under the uniform density: reported as heavy-tailed); the power warp p ∝ x^-alpha makes
#   f/p constant (zero variance).
name: importance
description: >
  Independent and jittered sampling, each with the uniform density and a fitting importance
  density: a Gaussian peak with a truncated normal warp, singular products with a power warp.
seed: 1
trials: 200
dims: [1, 2, 3]
ns: {min: 16, max: 16384, count: 6}
integrands:
  - name: genz_gaussian
    a: 5.0
    u: 0.5
    warps:
      - name: identity
      - name: truncated_normal
        mean: 0.5
        std: 0.2
  - name: singular_product
    label: singular_0.25
    alpha: 0.25
    warps:
      - name: identity
      - name: power
        alpha: 0.25
  - name: singular_product
    label: singular_0.5
    alpha: 0.5
    warps:
      - name: identity
      - name: power
        label: power_0.25
        alpha: 0.25
layouts:
  - name: independent
  - name: jittered
