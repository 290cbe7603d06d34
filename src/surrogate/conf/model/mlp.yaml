# All 64 flank stations at once
kind: mlp
width: 256
depth: 3
ensemble: 5
# The quality head's width; null: width. 128 on tpu95a (4000 steps, with the capacity head): a step 25 ms
# against 34, flank 0.0169 and capacity 0.060 against 0.0175 and 0.057, but quality 0.0021 against 0.0018
# and two collapses in the 24 test queries against none.
head_width: null
# The capacity head's width; null: head_width. CAPACITY_WIDTH_NOTE
capacity_width: 128
n_frequencies: 6   # unused by the MLP
