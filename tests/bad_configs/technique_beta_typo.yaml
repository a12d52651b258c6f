# expect: techniques[1].beta
name: technique_beta_typo
trials: 10
dims: [1]
ns: [64]
integrands: [sum_exp]
layouts: [independent]
techniques:
  - plain
  - name: control_variate
    function: sum_exp
    beta: pilott
