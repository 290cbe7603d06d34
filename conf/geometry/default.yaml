# Finger dimensions, mm (DESIGN.md; t tuned from 2.0 to 1.5, see README)
L: 100.0
W: 30.0
t: 1.5
b: 20.0
tip_margin: 5.0
element_size: 2.5
