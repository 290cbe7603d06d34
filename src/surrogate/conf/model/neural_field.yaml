# A coordinate network g(inputs, s) with Fourier features of the arc length s
kind: neural_field
width: 128
depth: 4
ensemble: 5
# The quality head's width, and the capacity head's; null: width, head_width (see mlp.yaml).
head_width: null
capacity_width: 64
n_frequencies: 6
