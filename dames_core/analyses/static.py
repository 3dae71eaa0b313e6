"""Static analysis (kd = 2, thesis 3.3): the structure under usl loads and gravity.

One configuration: the initial coordinates, with the loops and constraints solved
first when the model has any.  Then K X = P with P = usl + weights, and the
deflections X, the element loads Pe, the natural loads and the reactions, as one
row at t = 0.  ``StructureStep`` is the part shared with the inverse dynamics.
"""
from __future__ import annotations

import numpy as np

from .. import accel
from ..errors import AnalysisFailure
from .common import Setup, keeping_partial


#: why a model whose elements are all virtual has no structure output (its structure
#: would have no freedom, no support and no element: loads would have nowhere to go)
NO_STRUCTURE = ("every element is virtual (ar = ami = 0): there is no structure to carry "
                "the loads")


class StructureStep:
    """Loads and solve of the structure at one state, as Results row extras."""

    def __init__(self, setup: Setup, masses=None):
        self.setup = setup
        asm = setup.assembly
        self.structure = asm.structure()
        self.loads = asm.loads(self.structure, masses if masses is not None else asm.masses())
        st = self.structure
        setup.n_free = st.n_active
        self.accelerators = set()     # those the structure's solves took

    def label(self, builder):
        """Column names of X and of the extras this step adds."""
        for name, labels in self.labels():
            builder.extra_labels[name] = list(labels)

    def labels(self) -> tuple:
        """((extra, its column names), ...) of X and the extras: the topology's."""
        st, g = self.structure, self.setup.geom
        return (("X", tuple(st.roles.active)),
                ("loads", tuple(f"P{n}" for n in st.roles.active)),
                ("reactions", tuple(st.reaction_labels)),
                ("driving_loads", tuple(st.driving_labels)),
                ("natural_loads", tuple(f"{name} e{ne}" for ne in g.element_numbers
                                        for name in ("N", "Mi", "Mt"))))

    def row(self, t, q, qd, qdd):
        """dict of add_row keywords: X, element_loads and the extras at this state."""
        return self.rows([t], [q], [qd], [qdd])[0]

    def rows(self, times, Q, Qd, Qdd, joints=None) -> list:
        """:meth:`row` of K states (times (K,), Q, Qd, Qdd (K, M)): the loads state by
        state, the structure solved for all at once (``Structure.solve`` of K states);
        ``joints``: each state's ``geom.joint_kinematics`` when the caller has them."""
        if not self.structure.elastic.size:   # (a chain of rigid massless rods)
            raise AnalysisFailure(NO_STRUCTURE, time=times[0])
        uc, st = self.setup.uc, self.structure
        Q = np.asarray(Q, float)
        P, P_held = np.empty((len(Q), st.n_active)), np.empty((len(Q), st.n_reactions))
        for i, (t, q, qd, qdd) in enumerate(zip(times, Q, Qd, Qdd)):
            usl = uc.loads(t, q.copy(), qd.copy(), qdd.copy())
            P[i], P_held[i] = self.loads.assemble(t, q, qd, qdd, usl,
                                                  None if joints is None else joints[i])
        sol = st.solve(Q, P, P_held, t=times)
        if st.accelerator:
            self.accelerators.add(st.accelerator)
        Pe = sol.Pe.copy()
        Pe[:, self.setup.geom.virtual] = 0.0     # virtual elements carry no load
        drive = st.driving_loads(sol.reactions)
        return [dict(X=sol.X[i], element_loads=Pe[i], loads=P[i], reactions=sol.reactions[i],
                     driving_loads=drive[i], natural_loads=sol.natural[i].ravel())
                for i in range(len(Q))]

    def finish(self, builder, message=""):
        builder.warnings.extend(w for w in self.loads.warnings if w not in builder.warnings)
        for name in self.accelerators:
            accel.record(builder.info, name)
        return self.setup.finish(builder, message)


def solve(assembly, opts):
    setup = Setup(assembly, opts, kind="static")
    model = setup.model
    step = StructureStep(setup)
    b = setup.builder(1)
    step.label(b)
    q = np.array(model.initial_coordinates(), dtype=float)
    zero = np.zeros_like(q)
    with keeping_partial(b):
        if setup.system.m:
            kin = setup.kinematics()
            kin.check_counts()
            q, _ = kin.solve_position(0.0, q)
        setup.add_row(b, 0.0, q, zero, zero, **step.row(0.0, q, zero, zero))
        yield setup.progress(1, 1, 0.0)
    return step.finish(b)
