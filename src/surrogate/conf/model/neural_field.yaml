# A coordinate network g(inputs, s) with Fourier features of the arc length s
kind: neural_field
width: 128
depth: 4
ensemble: 5
# The quality and capacity heads' width; null: width (see mlp.yaml).
head_width: null
n_frequencies: 6
