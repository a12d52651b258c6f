# The minimal rendering scenes: pixel antialiasing, a cosine lobe on the hemisphere, and a
# disk light sampled by area, each with the warps that map onto its domain.
#
# cosine_lobe with exponent 1 under the cosine-weighted warp is exact (zero variance), as is
# the unoccluded disk light under irradiance_disk (p proportional to f; ratio = radius /
# height); the occluder adds a visibility edge (discontinuous), which no warp removes.
name: scenes
description: >
  Rendering scenes: pixel coverage by an edge and by a disk, a cosine lobe with uniform and
  cosine-weighted hemisphere warps, a disk light sampled by the concentric and the polar map
  and by its irradiance density, with and without an occluder.
seed: 1
trials: 200
dims: [2]
ns: {min: 16, max: 16384, count: 6}
integrands:
  - name: pixel_edge
  - name: pixel_disk
  - name: cosine_lobe
    label: cosine_lobe_1
    exponent: 1.0
    warps: [uniform_hemisphere, cosine_hemisphere]
  - name: cosine_lobe
    label: cosine_lobe_8
    exponent: 8.0
    warps: [uniform_hemisphere, cosine_hemisphere]
  - name: disk_light
    warps: [concentric_disk, polar_disk, {name: irradiance_disk, ratio: 1.0}]
  - name: disk_light
    label: disk_light_occluded
    occluder_height: 0.5
    occluder_edge: 0.3
    warps: [concentric_disk, polar_disk, {name: irradiance_disk, ratio: 1.0}]
layouts:
  - name: independent
  - name: jittered
  - name: multi_jittered
  - name: sobol
