# The reproduction pipeline: simulate -> aggregate -> plot -> report (and record).
# One stage instance per experiment of params.yaml; each names only the params keys it reads, so
# changing one experiment re-runs only that experiment's chain (and the report).
stages:
  simulate:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline.simulate ${key}
      deps:
        - pipeline/simulate.py
        - pipeline/experiments.py
        - pipeline/common.py
        - latent/agents.py
        - latent/cache.py
        - latent/grid.py
        - latent/kernel.py
        - latent/mazes.py
        - latent/simulate.py
        - latent/world.py
        - latent/maps
      params:
        - experiments.${key}
      outs:
        # cache: false: the library's results cache already holds these runs (keyed by config);
        # a second copy in DVC's cache would only cost time and disk.
        - results/${key}/runs.parquet:
            cache: false

  aggregate:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline.aggregate ${key}
      deps:
        - pipeline/aggregate.py
        - pipeline/latent_stage.py
        - pipeline/experiments.py
        - pipeline/common.py
        - latent/stats.py
        - latent/latent_learning.py
        - latent/grid.py
        - latent/mazes.py
        - latent/world.py
        - latent/maps
        - results/${key}/runs.parquet
      params:
        - bootstrap
        - experiments.${key}
      outs:
        - results/${key}/curves.csv
        - results/${key}/cumulative.csv
      metrics:
        - results/${key}/metrics.json

  plot:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline.plot ${key}
      deps:
        - pipeline/plot.py
        - pipeline/latent_stage.py
        - results/${key}/curves.csv
        - results/${key}/metrics.json
      plots:
        - figures/${key}.png:
            cache: false
      outs:
        - figures/${key}.svg:
            cache: false

  record:
    foreach: ${experiments}
    do:
      cmd: python -m pipeline.record ${key}
      deps:
        - pipeline/record.py
        - latent/record.py
        - latent/recording.py
        - results/${key}/cumulative.csv
      params:
        - experiments.${key}
      outs:
        - recordings/${key}.rrd:
            cache: false

  latent-sensitivity:
    cmd: python -m pipeline.latent_stage sensitivity
    deps:
      - pipeline/latent_stage.py
      - latent/latent_learning.py
      - latent/stats.py
      - latent/agents.py
      - latent/cache.py
      - latent/grid.py
      - latent/kernel.py
      - latent/mazes.py
      - latent/simulate.py
      - latent/world.py
      - latent/maps
    params:
      - bootstrap
      - latent_sensitivity
    outs:
      - results/latent-sensitivity/sensitivity.csv
    metrics:
      - results/latent-sensitivity/metrics.json
    plots:
      - figures/latent-sensitivity.png:
          cache: false
      - figures/latent-sensitivity.svg:
          cache: false

  report:
    cmd: python -m pipeline.report
    deps:
      - pipeline/report.py
      - pipeline/latent_stage.py
      # one line per experiment (tests/test_pipeline.py checks this list against params.yaml)
      - results/paper-blocking/metrics.json
      - results/paper-shortcut/metrics.json
      - results/sb-dyna-maze/metrics.json
      - results/sb-blocking/metrics.json
      - results/sb-shortcut/metrics.json
      - results/latent-tmaze/metrics.json
      - results/latent-tolman-honzik/metrics.json
      - results/latent-sensitivity/metrics.json
    outs:
      - REPORT.md:
          cache: false
