stages:
  generate:
    cmd: python -m surrogate.generate +experiment=${experiment}
    deps:
      - src/surrogate
      - conf
    params:
      - experiment
    outs:
      - data/fe/${experiment}
