stages:
  generate:
    cmd: python -m surrogate.generate +experiment=${experiment}
    deps:
      - src/surrogate  # the configs (src/surrogate/conf) and the object library with it
    params:
      - experiment
    outs:
      - data/fe/${experiment}
  train:
    cmd: python train.py +experiment=${experiment} train.progress=false
    deps:
      - data/fe/${experiment}
      - src/surrogate  # the configs (src/surrogate/conf) and the object library with it
      - train.py
    params:
      - experiment
    outs:
      - models/${experiment}
    metrics:
      - reports/${experiment}/metrics.json:
          cache: false
    plots:
      - reports/${experiment}/parity.png:
          cache: false
      - reports/${experiment}/flanks.png:
          cache: false
  evaluate:
    cmd: python -m surrogate.evaluate +experiment=${experiment}
    deps:
      - models/${experiment}
      - data/fe/${experiment}
      - src/surrogate  # the configs (src/surrogate/conf) and the object library with it
    params:
      - experiment
    outs:
      - data/fe/${experiment}_lookup
    metrics:
      - reports/${experiment}/selection.json:
          cache: false
    plots:
      - reports/${experiment}/selection_maps.png:
          cache: false
