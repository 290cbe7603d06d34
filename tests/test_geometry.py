"""The fin-ray frame: ribs, shared joints, and what invalid designs get."""

import numpy as np
import pytest

from surrogate import FingerGeometry, FinRayDesign, Frame, build_frame


def test_default_finger_frame():
    g = FingerGeometry()
    frame = build_frame(FinRayDesign(0.8, 10.0), g)
    x, y = frame.nodes.T
    # front flank straight from (0, 0) to the tip, base to tip
    assert np.allclose(x[frame.front], 0.0)
    assert np.all(np.diff(y[frame.front]) > 0) and y[frame.front][0] == 0 and y[frame.front][-1] == g.L
    assert sorted(map(tuple, frame.nodes[frame.base])) == [(-g.W, 0.0), (0.0, 0.0)]
    # ribs: horizontal members at k*h up to L - tip_margin, rib thickness a
    ribs = frame.thickness == 0.8
    heights = np.unique(np.round(frame.nodes[frame.elements[ribs]][:, :, 1], 9))
    assert np.allclose(heights, 10.0 * np.arange(1, 10))
    # every element at most element_size long
    assert frame.lengths.max() <= g.element_size + 1e-9
    # rib ends share nodes with both flanks: the graph is connected through them
    assert len(frame.front_elements) == len(frame.front) - 1


def test_rib_angle_meets_the_back_flank():
    g = FingerGeometry()
    frame = build_frame(FinRayDesign(0.8, 12.0, rib_angle=0.3), g)
    ribs = frame.elements[frame.thickness == 0.8]
    back_end = frame.nodes[ribs[:, 0]]
    on_back = np.isclose(back_end[:, 0], -g.W * (1 - back_end[:, 1] / g.L))
    assert on_back.sum() >= 1
    seg = frame.nodes[ribs[:, 1]] - frame.nodes[ribs[:, 0]]
    assert np.allclose(np.arctan2(-seg[:, 1], seg[:, 0]), -0.3)


@pytest.mark.parametrize(
    "a, h, word",
    [
        (-1.0, 10.0, "a = -1.0 mm"),
        (float("nan"), 10.0, "a = nan"),
        (10.0, 10.0, r"\(0, h\)"),
        (0.5, 0.0, "h = 0.0 mm"),
        (0.5, float("inf"), "h = inf"),
    ],
)
def test_invalid_design(a, h, word):
    with pytest.raises(ValueError, match=word):
        FinRayDesign(a, h)


def test_no_rib_fits():
    with pytest.raises(ValueError, match="no rib fits"):
        build_frame(FinRayDesign(1.0, 96.0))


def test_invalid_geometry():
    with pytest.raises(ValueError, match="L = -1"):
        FingerGeometry(L=-1.0)
    with pytest.raises(ValueError, match="tip_margin"):
        FingerGeometry(tip_margin=200.0)


def test_frame_by_hand_is_validated():
    nodes = np.array([[0.0, 0.0], [10.0, 0.0]])
    Frame(nodes, np.array([[0, 1]]), np.array([1.0]), 5.0, base=np.array([0]))
    with pytest.raises(ValueError, match="thickness"):
        Frame(nodes, np.array([[0, 1]]), np.array([1.0, 2.0]), 5.0)
    with pytest.raises(ValueError, match="node ids"):
        Frame(nodes, np.array([[0, 2]]), np.array([1.0]), 5.0)
    with pytest.raises(ValueError, match="nodes of shape"):
        Frame(np.zeros((2, 3)), np.array([[0, 1]]), np.array([1.0]), 5.0)
    with pytest.raises(ValueError, match="zero length"):
        Frame(np.zeros((2, 2)), np.array([[0, 1]]), np.array([1.0]), 5.0)
    with pytest.raises(ValueError, match="integers"):
        Frame(nodes, np.array([[0.0, 1.0]]), np.array([1.0]), 5.0)


def test_finger_frames_get_rigid_zones_at_every_rib_flank_joint_and_nowhere_else():
    g = FingerGeometry()
    design = FinRayDesign(0.8, 10.0)
    frame = build_frame(design, g)
    assert frame.shear and frame.strip
    n_ribs = 9
    zoned = frame.offsets > 0
    # each joint: the flank element below and above it on both flanks, and the rib's own end
    assert zoned.sum() == 6 * n_ribs
    front = set(frame.front_elements.tolist())
    for e in np.flatnonzero(zoned.any(axis=1)):
        ends = frame.nodes[frame.elements[e]]
        if e in front:
            # half of the rib's half-width along the vertical flank, which the rib meets square
            assert frame.offsets[e].max() == pytest.approx(g.joint_zone * design.a / 2)
        elif frame.thickness[e] == design.a and ends[1, 0] == 0.0 and frame.offsets[e, 1] > 0:
            assert frame.offsets[e, 1] == pytest.approx(g.joint_zone * g.t / 2)
    # the back flank leans, so a rib meets it at an angle and overlaps it longer
    ribs = np.flatnonzero(frame.thickness == design.a)
    back_zone = frame.offsets[ribs, 0].max()
    lean = np.arctan(g.W / g.L)
    assert back_zone == pytest.approx(g.joint_zone * g.t / 2 / np.cos(lean))


def test_the_classic_frame_has_no_zones_shear_or_strip_law():
    frame = build_frame(FinRayDesign(0.8, 10.0), FingerGeometry().classic())
    assert not frame.shear and not frame.strip and not frame.offsets.any()
    same_mesh = build_frame(FinRayDesign(0.8, 10.0))
    assert np.array_equal(frame.nodes, same_mesh.nodes) and np.array_equal(frame.elements, same_mesh.elements)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"joint_zone": 1.5}, "joint_zone"),
        ({"joint_zone": -0.1}, "joint_zone"),
        ({"shear": "yes"}, "shear"),
        ({"joints": 1}, "joints"),
    ],
)
def test_bad_frame_model_options_raise(kwargs, word):
    with pytest.raises(ValueError, match=word):
        FingerGeometry(**kwargs)
