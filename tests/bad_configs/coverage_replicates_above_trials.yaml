# expect: coverage.replicates[1]
name: broken
seed: 1
trials: 20
dims: [2]
ns: [16, 64]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
coverage:
  replicates: [5, 30]
