# expect: ns[0]: technique antithetic with layout sobol needs n = 2 m
name: technique_inadmissible_n
trials: 10
dims: [2]
ns: [63]
integrands: [sum_exp]
layouts: [independent, sobol]
techniques: [antithetic]
