name: zsobol_images
description: >
  Screen-space error (Ahmed and Wonka 2020): each cell's 4096 trials are the pixels of a
  64 x 64 image, n = 16 samples per pixel. ZSobol (pixels share one scrambled Sobol' sequence
  through their Morton codes) against per-pixel Owen-scrambled Sobol' (fast_owen, the same
  scramble ZSobol uses; and the exact nested scramble) and independent points, on the same
  integrand in every pixel (a smooth Gaussian, a disk edge) and on a disk seen through the
  pixels. Blue-noise error shows as a low share of the error energy at low frequencies at an
  equal per-pixel variance.
seed: 2020
trials: 4096
image: [64, 64]
dims: [2]
ns: [16]
integrands:
  - {name: genz_gaussian, label: gaussian, a: [3.0, 3.0], u: [0.4, 0.6]}
  - {name: pixel_disk, label: disk_edge}
  - {name: image_disk, label: disk_scene, center: [0.5, 0.5], radius: 0.35}
layouts:
  - {name: zsobol}
  - {name: sobol, label: sobol_fast_owen, scramble: fast_owen}
  - {name: sobol, label: sobol_owen, scramble: owen}
  - {name: independent}
