# A small dataset for tests and quick looks (at most 200 cases)
defaults:
  - default
  - _self_
n_samples: 160
out: data/fe/small
chunk_size: 32
