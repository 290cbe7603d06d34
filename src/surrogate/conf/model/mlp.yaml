# All 64 flank stations at once
kind: mlp
width: 256
depth: 3
ensemble: 5
# The quality head's width; null: width. 128 on tpu95a (4000 steps, with the capacity head): a step 25 ms
# against 34, flank 0.0169 and capacity 0.060 against 0.0175 and 0.057, but quality 0.0021 against 0.0018
# and two collapses in the 24 test queries against none.
head_width: null
# The capacity head's width; null: head_width. Trained apart for 63 epochs on tpu95a (python
# benchmarks/capacity_width.py, medians of 3 seeds): 64, 128, 256 units give the capacity error 0.0560,
# 0.0566, 0.0594 and feasible accuracy 0.9905, 0.9893, 0.9894, in 22, 47, 116 s on one core.
capacity_width: 64
n_frequencies: 6   # unused by the MLP
