# expect: trials
name: broken
seed: 1
trials: many
dims: [2]
ns: [16, 64]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
