# expect: integrands[0].radius
name: broken
seed: 1
trials: 20
dims: [2]
ns: [16, 64]
integrands:
  - name: ball
    radius: 0.75
layouts:
  - name: jittered
