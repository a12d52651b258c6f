# Numerically hard cases. What each group must show:
# - singular_product at alpha 0.25 / 0.45 / 0.6 / 0.75: no inf or NaN; for alpha >= 1/2 the
#   variance of plain (and stratified) sampling is infinite: the report says so (f is
#   unbounded and its tail index is below 2) instead of fitting a slope; the power warp with
#   the same alpha makes every estimate exact;
# - sharp peaks (a = 200 in 1D, a = 50 in 2D): the asymptotic window drops the
#   pre-asymptotic small N (N^(1/d) below a) and fits the rest;
# - the corner peak in 8 and 10 dimensions: an exact value that stays accurate, and a bounded
#   integrand whose sample tail is heavy at these N;
# - an oscillatory integral of ~0: errors normalised by the integral of |f| (normalised_rmse);
# - f + 1e8: the same variances as f itself (compare product_exp with product_exp_plus_1e8);
# - 12 dimensions: jittered at the one admissible N = 2^12, a fixed grid of 2^12 cells.
name: hard_cases
description: >
  Singular integrands with and without the matching power warp, sharp Genz peaks, the corner
  peak in high dimension, a near-zero oscillatory integral, a 1e8 offset and 12 dimensions.
seed: 7
trials: 200
ns:
  1: {min: 16, max: 65536, count: 7}
  2: {min: 16, max: 65536, count: 7}
  8: {min: 256, max: 65536, count: 5}
  10: {min: 1024, max: 65536, count: 4}
  12: {min: 4096, max: 65536, count: 4}
integrands:
  - {name: singular_product, label: singular_0.25, alpha: 0.25, dims: [1, 2],
     warps: [identity, {name: power, alpha: 0.25}]}
  - {name: singular_product, label: singular_0.45, alpha: 0.45, dims: [1, 2],
     warps: [identity, {name: power, alpha: 0.45}]}
  - {name: singular_product, label: singular_0.6, alpha: 0.6, dims: [1, 2],
     warps: [identity, {name: power, alpha: 0.6}]}
  - {name: singular_product, label: singular_0.75, alpha: 0.75, dims: [1, 2],
     warps: [identity, {name: power, alpha: 0.75}]}
  - {name: genz_gaussian, label: gaussian_a200, a: 200.0, u: 0.5, dims: [1]}
  - {name: genz_product_peak, label: product_peak_a200, a: 200.0, u: 0.5, dims: [1]}
  - {name: genz_gaussian, label: gaussian_a50, a: 50.0, u: 0.5, dims: [2]}
  - {name: genz_product_peak, label: product_peak_a50, a: 50.0, u: 0.5, dims: [2]}
  - {name: genz_corner_peak, label: corner_peak, a: 1.0, dims: [8, 10]}
  - {name: genz_oscillatory, label: oscillatory_zero, a: 4.0, u: 0.6133802276324186, dims: [2]}
  - {name: product_exp, label: product_exp, dims: [2]}
  - {name: product_exp, label: product_exp_plus_1e8, offset: 1.0e8, dims: [2]}
  - {name: sum_squared, label: sum_squared_12d, dims: [12]}
layouts:
  - name: independent
  - name: jittered
  - {name: grid, label: grid_2, strata: 2}
