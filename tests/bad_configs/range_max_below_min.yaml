# expect: ns: max (16) must be >= min (64)
name: broken
seed: 1
trials: 20
dims: [2]
ns: {min: 64, max: 16, count: 3}
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
