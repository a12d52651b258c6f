# expect: seed
name: broken
seed: .nan
trials: 20
dims: [2]
ns: [16, 64]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
