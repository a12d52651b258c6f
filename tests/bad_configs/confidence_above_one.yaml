# expect: confidence
name: broken
seed: 1
trials: 20
dims: [2]
ns: [16, 64]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
confidence: 95
