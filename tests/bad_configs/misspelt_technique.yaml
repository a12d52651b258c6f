# expect: techniques[0].name: unknown technique 'antithetik' (did you mean 'antithetic'?)
name: misspelt_technique
trials: 10
dims: [1]
ns: [64]
integrands: [sum_exp]
layouts: [independent]
techniques: [antithetik]
