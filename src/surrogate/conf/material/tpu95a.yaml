# TPU 95A (the paper's datasheet), MPa
name: TPU 95A
E: 26.0
nu: 0.48
yield_strength: 8.6
breaking_strength: 39.0
