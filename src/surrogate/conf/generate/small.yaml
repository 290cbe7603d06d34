# A small dataset for tests and quick looks (40 cases, 160 rows)
defaults:
  - default
  - _self_
n_cases: 40
forces_per_case: 4
chunk_size: 8
