# expect: ns[1]
name: broken
seed: 1
trials: 20
dims: [2]
ns: [16, 10]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
