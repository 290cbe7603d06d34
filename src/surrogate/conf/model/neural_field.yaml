# A coordinate network g(inputs, s) with Fourier features of the arc length s
kind: neural_field
width: 128
depth: 4
ensemble: 5
n_frequencies: 6
