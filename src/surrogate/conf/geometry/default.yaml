# Finger dimensions, mm (DESIGN.md; t tuned from 2.0 to 1.5, see README)
L: 100.0
W: 30.0
t: 1.5
b: 20.0
tip_margin: 5.0
element_size: 2.5
# The frame model (docs: the physics and its validation); all false = the classic centre-line frame
joints: true      # rigid end zones where ribs meet flanks ...
joint_zone: 0.5   # ... of this fraction of the adjoining member's half-width
shear: true       # Timoshenko shear, k = 5/6
strip: true       # the wide-strip (anticlastic) moment-curvature law, Ashwell 1950
