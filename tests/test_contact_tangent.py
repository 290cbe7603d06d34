"""Contact: the loads' tangent and delta-coupling against finite differences at a real grasp state,
and the layout of the contact points along the flank."""

import numpy as np
import pytest

from surrogate import FingerGeometry, FinRayDesign, Superquadric, build_frame, simulate_grasp
from surrogate.fe.assembly import BandedAssembler
from surrogate.fe.contact import RigidContact
from surrogate.simulate import contact_spacing


@pytest.mark.parametrize("e2", [1.0, 0.3])
def test_contact_tangent_and_coupling_are_the_derivatives_of_the_loads(can, e2, rng):
    from surrogate import Superquadric

    obj = Superquadric(can.a1, can.a2, e2)
    r = simulate_grasp(FinRayDesign(0.8, 10.0), obj, 2.0, keep_state=True)
    st = r.state
    frame, t = st.frame, 1.5
    centre = st.object_centre + np.array([r.base_displacement, 0.0])
    # a softer law than the solver's final one, so that finite differences resolve it
    contact = RigidContact.on_flank(frame, obj, centre, 200.0 * 2.0 / t, 0.01 * t, contact_spacing(obj, t))
    asm = BandedAssembler(len(frame.nodes), frame.elements, frame.base)
    ids = contact.element_ids

    def loads(u: np.ndarray, delta: float) -> np.ndarray:
        return asm.vector(contact.state(frame.nodes, u.reshape(-1, 3), delta).element_force, ids)

    u0, delta = st.displacements.reshape(-1), r.base_displacement
    cs = contact.state(frame.nodes, u0.reshape(-1, 3), delta)
    assert cs.active.sum() >= 5
    dofs = asm.element_dofs[ids]
    K = np.zeros((u0.size, u0.size))
    for e, d in enumerate(dofs):
        K[np.ix_(d, d)] += cs.element_stiffness[e]
    coupling = asm.vector(cs.element_coupling, ids)
    h = 1e-6
    for _ in range(3):
        v = np.zeros_like(u0)
        touched = np.unique(dofs)
        v[touched] = rng.normal(size=touched.size) * np.tile([1.0, 1.0, 0.05], len(touched) // 3 + 1)[: touched.size]
        numeric = (loads(u0 + h * v, delta) - loads(u0 - h * v, delta)) / (2 * h)
        # the element stiffness adds to the residual internal - contact: it is -d(loads)/du
        assert np.allclose(-numeric, K @ v, atol=1e-5 * np.abs(K @ v).max())
    numeric = (loads(u0, delta + h) - loads(u0, delta - h)) / (2 * h)
    assert np.allclose(-numeric, coupling, atol=1e-5 * np.abs(coupling).max())


def test_contact_points_are_fine_only_where_the_object_is_sharp():
    from surrogate.contact_points import contact_spacings

    g = FingerGeometry()
    frame = build_frame(FinRayDesign(0.8, 10.0), g)
    mid = 0.5 * frame.nodes[frame.elements[frame.front_elements]][:, :, 1].sum(axis=1)  # element heights
    pointed = contact_spacings(Superquadric(20.0, 20.0, 1.4), frame, g.L / 2, g.t, reach=10.0)
    finest = contact_spacing(Superquadric(20.0, 20.0, 1.4), g.t)
    assert np.allclose(pointed[np.abs(mid - g.L / 2) < 5.0], finest)  # the tip faces the grasp height
    # the object's top and bottom tips (at +-a2) face up and down, beyond them only flank, far from any
    assert np.allclose(pointed[np.abs(mid - g.L / 2) > 20.0 + 10.0 + 5.0], 0.5 * g.t)
    round_ = contact_spacings(Superquadric(30.0, 30.0, 1.0), frame, g.L / 2, g.t, reach=10.0)
    assert np.all(round_ >= contact_spacing(Superquadric(30.0, 30.0, 1.0), g.t) - 1e-12)
    with pytest.raises(ValueError, match="contact_reach = -1"):
        simulate_grasp(FinRayDesign(0.8, 10.0), Superquadric(20.0, 20.0, 1.4), 2.0, contact_reach=-1.0)


def test_the_per_element_layout_matches_the_finest_spacing_everywhere():
    g = FingerGeometry()
    for obj in (Superquadric(20.0, 25.0, 1.4), Superquadric(30.0, 20.0, 0.2)):
        laid = simulate_grasp(FinRayDesign(0.6, 12.0), obj, 4.0)
        fine = simulate_grasp(FinRayDesign(0.6, 12.0), obj, 4.0, contact_spacing=contact_spacing(obj, g.t) / g.t)
        assert laid.status == fine.status
        assert np.max(np.abs(laid.flank - fine.flank)) < 1e-3 * laid.max_deflection
        assert abs(laid.quality - fine.quality) < 1e-3


@pytest.mark.parametrize("e2", [0.3, 1.0, 1.8])
def test_the_first_touch_is_where_the_smallest_exact_gap_closes(can, e2):
    """first_touch measures exactly only the points that may hold the smallest gap: every point
    measured afresh at its answer must touch (gap 0), and none a micron before."""
    from surrogate.fe.solver import Structure
    from surrogate.fe.touch import first_touch
    from surrogate.materials import TPU95A

    obj = Superquadric(can.a1, 0.8 * can.a2, e2)
    g = FingerGeometry()
    frame = build_frame(FinRayDesign(0.8, 10.0), g)
    centre = np.array([g.t / 2 + 1.0 + obj.a1, g.L / 2])
    contact = RigidContact.on_flank(frame, obj, centre, 100.0, 0.003 * g.t, contact_spacing(obj, g.t))
    st = Structure(frame, TPU95A)
    delta = first_touch(st, contact)
    u = np.zeros((st.n_nodes, 3))
    radius = contact.radius[contact.owner]
    for at, low, high in ((delta, -1e-9, 1e-9), (delta - 1e-3, 1e-4, 1.01e-3)):
        gap = contact.gaps(frame.nodes, u, at).distance - radius  # no warm start: every point afresh
        assert low <= gap.min() <= high
