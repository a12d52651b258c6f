# expect: trails
name: broken
trails: 20
dims: [2]
ns: [16, 64]
integrands: [genz_gaussian]
layouts: [jittered]
