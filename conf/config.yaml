# Root config. Pick an experiment with `+experiment=NAME` (conf/experiment/NAME.yaml holds only
# deltas); `experiment` is deliberately not in the defaults list, so `+experiment=` works.
defaults:
  - material: tpu95a
  - geometry: default
  - generate: default
  - _self_

# Options of simulate_grasp shared by every case (they are part of the dataset's physics hash).
grasp:
  gap: 1.0            # mm, clearance between the flank surface and the object at the start
  grasp_height: null  # mm above the base; null = L / 2
  safety_factor: 1.0  # allowed stress = yield strength / safety factor

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
