# All 64 flank stations at once
kind: mlp
width: 256
depth: 3
ensemble: 5
n_frequencies: 6   # unused by the MLP
