# expect: more than the memory budget of 1.0 KiB
name: broken
seed: 1
trials: 20
dims: [2]
ns: [16, 64]
integrands:
  - name: genz_gaussian
layouts:
  - name: jittered
memory_budget: 1KiB
