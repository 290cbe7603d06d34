"""The contact loads' tangent and delta-coupling against finite differences, at a real grasp state."""

import numpy as np
import pytest

from surrogate import FinRayDesign, simulate_grasp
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
