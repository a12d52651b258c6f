# stratbench bench: speed against error, the RNG bound and peer libraries.
# Run: stratbench bench [--config configs/bench.yaml] [--out results/bench] [--parts ...]
#      [--no-memory] [--quick] [--device cuda]   (python -m stratbench bench ... is the same)
# Every key's default: a --config file overrides any of them and keeps the rest; unknown keys
# and bad values are errors named by key path (types in stratbench.bench.settings.SECTIONS).
# Every comparison is a ratio of medians of interleaved repeats measured in one process.

seed: 0
threads: null            # torch threads and engine workers; null keeps torch's default

throughput:              # f(x) = prod cos(x_i) against torch.rand, naive torch, numpy, scipy.stats.qmc
  dim: 4
  n: 4096                # 2^12: admissible for every layout in dim 4 (jittered 8^4, sobol 2^12)
  trials: 256
  repeats: 21
  warmup: 1
  layouts: all
  variants:              # timed beside each layout's default (sobol: lms; halton: permute_digits)
    sobol_none: {name: sobol, scramble: none}
    sobol_shift: {name: sobol, scramble: shift}
    sobol_owen: {name: sobol, scramble: owen}
    sobol_fast_owen: {name: sobol, scramble: fast_owen}
    halton_owen: {name: halton, scramble: owen}
  scipy: true            # LatinHypercube, Sobol (random_base2), Halton looped over the trials
  torch_sobol: true      # torch.quasirandom.SobolEngine(scramble=True) looped over the trials
  tiny_trials: 100000    # many tiny trials: sobol against independent, trials x n
  tiny_n: 16
  tiny_repeats: 5

generation:              # ns per coordinate of forming one block of sets into a reused buffer
  dim: 4
  n: 4096
  sets: 256              # 256 x 4096 x 4: 33.5 MB of float64, far past the caches
  repeats: 2             # back-to-back groups per run: the case beside both bounds and its peers
  runs: 5                # each ratio's median per run; the table gives the five-run range
  layouts: all
  variants:              # sobol's other scrambles (its default is lms)
    sobol_none: {name: sobol, scramble: none}
    sobol_shift: {name: sobol, scramble: shift}
    sobol_owen: {name: sobol, scramble: owen}
    sobol_fast_owen: {name: sobol, scramble: fast_owen}
  dtypes: [float64, float32]
  scipy: true            # Sobol, Halton, LatinHypercube: a new seeded engine per set
  qmcpy: true            # DigitalNetB2 (LMS) and Lattice with replications (the qmcpy extra)
  torch_sobol: true      # torch.quasirandom.SobolEngine(scramble=True) per set
  nested_sets: 2         # QMCPy's nested uniform scramble (seconds per set) against sobol owen
  breakdown_layouts: [all]   # run_trials of f = sum x_i, stage by stage ([all] or labels)
  breakdown_repeats: 3

growth:                  # seconds against n, trials and dim; power-law exponents (OLS, 95% CI)
  layouts: all
  repeats: 3
  dim: 4
  ns: [1024, 2048, 4096, 8192, 16384, 32768, 65536]
  points_per_call: 524288  # n sweep: trials = points_per_call / n (same work, same blocks)
  n: 4096                # n of the trials and dim sweeps (rounded per layout and dim)
  trials: [32, 64, 128, 256, 512]   # from 2 engine blocks upwards
  dims: [1, 2, 3, 4, 6, 8]
  dim_trials: 128
  flag_margin: 0.15      # flag: exponent CI lower bound > expected (1) + flag_margin

precision:               # float32 against float64
  layouts: [independent, jittered, latin_hypercube, sobol]
  dim: 4
  n: 4096
  trials: 256
  repeats: 5
  accuracy_layouts: [independent, jittered]
  accuracy_n: 16777216   # 2^24 (= 64^4 for jittered)
  accuracy_trials: 2     # one trial per call, seeds seed..seed+accuracy_trials-1
  accuracy_memory_budget: 3GiB

memory:                  # peak RSS in a fresh subprocess, run first (skip with --no-memory or enabled: false)
  enabled: true
  layout: independent
  dim: 8
  n: 1048576             # 2^20; 1000 trials = 8.4e9 coordinates, 67 GB if materialised
  trials: 1000
  limit_gib: 1.5
  timeout_s: 900

streaming:               # any n in bounded memory (skip with --no-memory)
  enabled: true
  layouts: [independent, jittered, grid, padded, correlated_multi_jittered, latin_hypercube,
            multi_jittered, sobol, pmj02, halton, kronecker, lattice]
  dim: 2
  n: 1073741824          # 2^30 points per trial (lattice: its largest, 2^20), each layout in a fresh subprocess
  trials: 2
  limit_gib: 1.0
  timeout_s: 3600
  scaling_layout: independent
  scaling_n: 67108864    # 2^26: one trial on 1 and on scaling_threads threads
  scaling_threads: 2
  scaling_repeats: 5

point_cost:              # ns per point per layout against n, beside torch.rand
  layouts: all
  dim: 2
  ns: [4096, 65536, 1048576, 16777216]
  points_per_run: 4194304
  repeats: 3
  plot: true             # results/bench/point_cost.png (skipped without matplotlib)

efficiency:              # speed against error
  integrand: product_exp # prod exp(x_i), exact (e - 1)^d
  layouts: all
  dims: [2, 4]
  ns: [256, 1024, 4096, 16384, 65536]
  trials: 64
  repeats: 3             # independent seeds: MSE pooled, seconds per trial the median
  min_timing_seconds: 0.05  # each point timed over at least this long per repeat (small n: more calls)
  target_relative_rmse: 0.001
  plot: true             # results/bench/error_vs_time.png (skipped without matplotlib)
  by_dim:                # where stratification stops paying: jittered / independent, matched time
    dims: [1, 2, 3, 4, 5, 6, 7, 8]
    coordinates: [4096, 16384, 65536, 262144, 1048576]  # n*dim per trial; n rounded to M^d
    min_trials: 32
    max_trials: 1024
    max_coordinates: 4194304  # cheaper runs get more trials, up to max_trials
    times: [0.001, 0.01]      # seconds per trial at which the fitted MSEs are compared
    threshold: 1.05
    repeats: 2
    min_timing_seconds: 0.05  # as above, per point

discrepancy:             # quality.discrepancy batched against scipy.stats.qmc.discrepancy looped
  n: 4096
  dim: 4
  trials: 8              # sets per call (the same sets for both)
  repeats: 5
  warmup: 1
  kinds: [l2_star, centered, wrap_around, mixture]

families:                # layouts with costs of their own (run as the "families" part)
  cbc_log2_n: 20         # fast CBC lattice construction: n = 2^20 ...
  cbc_dims: 32           # ... by 32 components, uncached
  cbc_repeats: 3
  poisson_n: 1024        # poisson_disk against scipy.stats.qmc.PoissonDisk, same n and distance
  poisson_dim: 2
  poisson_radius: 0.75
  poisson_sets: 4
  poisson_repeats: 3
  acceptance_ns: [64, 256, 1024, 4096]   # candidates thrown per accepted point against n

tolerance:               # stratbench.integrate: cost to reach each tolerance, and the stopping rule's coverage
  integrands: [genz_gaussian, ball]   # shipped smooth and discontinuous (indicator of a ball, r = 0.45) cases
  dim: 2
  layouts: [independent, jittered, latin_hypercube, sobol, halton, lattice, pmj02]
  tolerances: [1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]   # absolute half-widths
  replicates: 10         # R per stage (Student-t interval, R - 1 degrees of freedom)
  level: 0.95
  runs: 40               # independent runs per layout and integrand (the coverage of their final intervals)
  max_n: 65536           # points per replicate at most: a run that needs more stops unconverged

cluster:                 # Dask scaling; run only when named: --parts cluster (needs the dask extra)
  trials: 384            # per cell of the CPU-bound config: 8 cells of dim 2, n = 65536, ~2 s each
  repeats: 7             # interleaved runs on 1 and on 2 workers
  cells: results/layouts/cells.csv   # a run's cells: the projection scales their measured seconds

startup:                 # fresh interpreters: import torch / stratbench, --help, list (bench.startup)
  repeats: 9             # interleaved rounds; medians
  warmup: 1              # rounds first, not timed (the OS file cache)
set_cost:                # seconds per set of the optimized and screen-space layouts
  layouts: [sliced_ot, gaussian_blue_noise, poisson_disk, zsobol, independent]
  dim: 2
  ns: [256, 1024, 4096]
  trials: 1              # sets per engine call
  repeats: 3

targets:                 # seconds ratios (lower is faster) unless named otherwise
  independent_vs_naive: 0.8
  independent_vs_raw_rand: 1.1
  layout_vs_independent:
    jittered: 1.2
    latin_hypercube: 1.5
    multi_jittered: 2.0
    correlated_multi_jittered: 1.5
    padded: 2.0
    sobol: 1.0           # lms: no per-point random number
    lattice: 1.0
    kronecker: 1.0
    orthogonal_array: 2.0
    halton: 2.0
    pmj02: 3.0
  variant_vs_independent:
    sobol_none: 1.0
    sobol_shift: 1.0
    sobol_owen: 3.0
    sobol_fast_owen: 1.5
  tiny_sobol_vs_independent: 2.0   # 10^5 trials of n = 16
  vs_peer: 0.5           # engine / scipy.stats.qmc or numpy counterpart: at least 2x faster
  generation_vs_write:   # forming a block / fill_ of the same buffer, worst of the runs
    sobol_none: 3.0
    sobol_shift: 3.0
    sobol: 3.0           # lms
    lattice: 3.0
    kronecker: 3.0
    halton: 5.0
  generation_vs_rng:     # forming a block / uniform_ into the same buffer, worst of the runs
    sobol_owen: 2.0
    sobol_fast_owen: 2.0
    pmj02: 2.0
    jittered: 1.2
    latin_hypercube: 1.2
    padded: 1.2
  generation_vs_qmcpy: 1.5   # QMCPy (replications) / forming sobol lms and lattice
  nested_vs_qmcpy: 100.0     # QMCPy's nested uniform scramble / sobol owen
  float32_not_slower: 1.0    # forming float64 / float32, every layout
  float32_generation_speedup:
    independent: 1.3
    jittered: 1.3
  float32_speedup: 1.4
  float32_relative_difference: 1.0e-6   # tables from before float32 drew its own uniforms
  one_trial_thread_speedup: 1.7
  discrepancy_vs_scipy: 0.1   # quality.discrepancy / scipy looped: at least 10x faster
  cbc_seconds: 10.0      # one uncached fast CBC construction at the families size
  startup_help_seconds: 0.5        # stratbench --help imports no torch
  startup_list_seconds: 0.5        # stratbench list reads the static index
  startup_import_over_torch: 0.3   # import stratbench + layouts, over import torch
