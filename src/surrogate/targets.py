"""A dataset's inputs and training targets as named tensors: `TrainingData`, what `to_tensors` makes.

torch is not imported here: the fields are torch tensors in training, numpy arrays once `numpy()`d.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    import torch

__all__ = ["TrainingData"]


class TrainingData(NamedTuple):
    """The rows of a dataset as the surrogate learns from them (N rows, S flank stations).

    A target exists where it means something: `masks` says which scalar target each row has, by
    the names below. The fields are float32 tensors (or arrays after `numpy`); a TensorDataset
    of them yields the same five fields per batch, in this order.
    """

    x: torch.Tensor  # shape=(N, 6), the inputs in the order of model.INPUTS: a, h mm, F N, a1, a2 mm, e2
    disp: torch.Tensor  # shape=(N, S, 2) mm, the flank minus the straight flank (0, s L); 0 where undefined
    scalars: torch.Tensor  # shape=(N, 4), the quality head's targets in the order of model.SCALARS
    masks: torch.Tensor  # shape=(N, 4) of 0/1, column j: whether the row has the target scalars[:, j]
    capacity: torch.Tensor  # shape=(N, 2), the log capacity (log N) and 1 where exact (0: a lower bound)

    # ---- the scalar targets, by name (columns of `scalars`) ----
    @property
    def quality(self) -> torch.Tensor:
        """(N,) w_G of the grasp: a target where `quality_valid`."""
        return self.scalars[:, 0]

    @property
    def overshot(self) -> torch.Tensor:
        """(N,) 1 where the grasp over-shot (collapsed past the object), else 0: a target where `not_failed`."""
        return self.scalars[:, 1]

    @property
    def feasible(self) -> torch.Tensor:
        """(N,) bool, the grasp did not over-shoot (`overshot` < 0.5)."""
        return self.scalars[:, 1] < 0.5

    @property
    def max_stress(self) -> torch.Tensor:
        """(N,) MPa, the largest stress in the finger: a target where `force_reached`."""
        return self.scalars[:, 2]

    @property
    def contact_force(self) -> torch.Tensor:
        """(N,) N, the closing force reached: a target where `not_failed`."""
        return self.scalars[:, 3]

    # ---- which targets a row has (columns of `masks`) ----
    @property
    def quality_valid(self) -> torch.Tensor:
        """(N,) 1 where the FE status is ok (a feasible grasp): w_G is a target."""
        return self.masks[:, 0]

    @property
    def not_failed(self) -> torch.Tensor:
        """(N,) 1 where the FE did not fail: the over-shot label, the force reached and the capacity
        are targets (the mask of `contact_force` too, the same column again)."""
        return self.masks[:, 1]

    @property
    def force_reached(self) -> torch.Tensor:
        """(N,) 1 where the FE did not fail and reached the target force F: the flank and the max
        stress are targets (an over-shot case that collapsed stops short of F)."""
        return self.masks[:, 2]

    # ---- the capacity (columns of `capacity`) ----
    @property
    def log_capacity(self) -> torch.Tensor:
        """(N,) log N, the largest closing force on the object, or a lower bound of it."""
        return self.capacity[:, 0]

    @property
    def capacity_exact(self) -> torch.Tensor:
        """(N,) 1 where the FE measured the capacity (a limit point or the stroke limit), 0 where
        it is a lower bound (the highest force reached)."""
        return self.capacity[:, 1]

    @property
    def n_stations(self) -> int:
        """S, the flank stations."""
        return int(self.disp.shape[1])

    def subset(self, rows: Any) -> TrainingData:
        """The rows `rows` of every field (an index array, a bool mask or a slice)."""
        return TrainingData(*(t[rows] for t in self))

    def numpy(self, dtype: Any = None) -> TrainingData:
        """Every field as a numpy array, cast to `dtype` when given."""
        return TrainingData(*(t.numpy() if dtype is None else t.numpy().astype(dtype) for t in self))
