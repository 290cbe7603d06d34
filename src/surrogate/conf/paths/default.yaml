# Where every job reads and writes, relative to the working directory (the repository root).
# The one place for paths: the generator, training, evaluation and the benchmarks read these keys.
dataset: data/fe/${name}          # the FE dataset: parquet chunks + manifest.json (generate writes, train reads)
models: models/${name}            # surrogate.pt + metadata.json (train writes, evaluate and predict_design read)
reports: reports/${name}          # metrics.json, the figures, selection.json
checkpoints: checkpoints/${name}  # Lightning's best checkpoint during the fit
optimum: data/fe/${name}_optimum  # evaluate: the FE brute-force maps, kept (a query's optimum never changes)
lookup: data/fe/${name}_lookup    # evaluate: the paper's stored grid (plan=grid over the library objects)
