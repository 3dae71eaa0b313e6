"""Forward dynamics (kd = 1 with primary coordinates, thesis 3.4): the motion of known loads.

The state is (phi_p, phidot_p) of the primary coordinates, plus two work integrals.
Every evaluation re-solves the ordinary coordinates by Newton from the previous
solution (coordinate partitioning), so each output satisfies the constraints.
The primary accelerations come from

* ``formulation='reduced'`` (default): d'Alembert in virtual work,
  (B^T Mq B) qdd_p = B^T (C - f0)  (:mod:`dames_core.dynamics`), no stiffness solve;
* ``formulation='thesis'``: steps 2-7 of thesis 3.4 -- the structure with the primary
  freedoms held, loaded by P_g1 + P_I2 qdd_p (eq. 29), solved (eq. 31-36), and the
  element loads at the primary freedoms equated to fpc(k) (eq. 37-38).

``integrator`` 'adaptive' (solve_ivp's ``method``, rtol, atol; dt is then the output
interval only), 'radau' or 'bdf' (implicit, for stiff springs: rtol, atol), 'rk4' or
'thesis' (eq. 40-41) at the step dt (:mod:`dames_core.integrators`).
At every output step the structure is solved as in inverse dynamics with the
accelerations found (X, Pe, reactions); the rows also carry ``drives`` (fpc),
``primary_loads`` (the element loads at the primary freedoms, eq. 37 with the
accelerations found), ``axial_drive_loads`` (the axial force -fpc(k) of an element
whose length is primary coordinate k: Example 3's spring struts) and ``energy``
(kinetic, potential, work of the loads usl+fpc, work of the rheonomic constraints, and
the total that must stay constant).
"""
from __future__ import annotations

import numpy as np

from .. import accel
from ..accel import tree
from ..dynamics import EquationsOfMotion
from ..errors import AnalysisFailure, EvaluationError, ModelError, Problem, UsageError
from ..integrators import IMPLICIT, IntegrationError, check_choice, integrate
from ..virtual_work import GeneralizedForces
from .common import Setup, keeping_partial, time_grid
from .static import StructureStep

FORMULATIONS = ("reduced", "thesis")
#: output rows whose structure is solved at once (``StructureStep.rows``): the rows
#: are added, and their progress reported, a chunk at a time
ROW_CHUNK = 64
ENERGY_LABELS = ["kinetic", "potential", "work of loads", "work of constraints", "total"]


def _partition(model) -> tuple:
    """(primary, ordinary): the 0-based indices of the primary and ordinary coordinates."""
    primary = np.array([int(p.k) - 1 for p in model.primaries], dtype=int)
    mask = np.ones(int(model.char.nco), bool)
    mask[primary] = False
    return primary, mask.nonzero()[0]


class Forward:
    """The pieces of one forward-dynamics run, built once from a model snapshot."""

    def __init__(self, setup: Setup):
        model, opts = setup.model, setup.opts
        self.setup = setup
        self.formulation = opts.get("formulation", "reduced")
        if self.formulation not in FORMULATIONS:
            raise UsageError(f"unknown formulation '{self.formulation}'; choose one of "
                             f"{', '.join(FORMULATIONS)}")
        check_choice(opts.get("integrator", "adaptive"), opts.get("method", "DOP853"))
        g = setup.geom
        self.primary, self.ordinary = _partition(model)
        self._kin = None
        if self.ordinary.size or setup.system.m:   # else nothing to solve, nothing to count
            self.kin.check_counts()
        self.roles = setup.roles
        self.masses = setup.assembly.masses()
        self.forces = GeneralizedForces(model, g, setup.uc, self.masses, self.roles)
        self.eom = EquationsOfMotion(g, self.masses, self.forces,
                                     self.kin if self.ordinary.size else None, self.primary)
        self.structure_step = StructureStep(setup, self.masses)   # sets setup.n_free
        self.structure_ok = True
        # where fpc(k) acts: checked now for the thesis formulation, else found when a
        # structure row first needs it (a chain's never does)
        self._slots = self._primary_slots(model) if self.formulation == "thesis" else None
        # elements whose length is a primary coordinate k: by virtual work their axial
        # force is -fpc(k) * sign (a spring strut; tension positive, as natural loads)
        self._axial = self._axial_struts(model)
        self.n = self.primary.size
        self.evaluations = 0
        self._memo = None
        self._free = self.eom.free and self.formulation == "reduced"
        self._drives = None

    @staticmethod
    def _axial_struts(model) -> tuple:
        """((element number, primary record, sign), ...) of the elements whose length is
        a primary coordinate."""
        rec = {int(p.k): i for i, p in enumerate(model.primaries)}
        return tuple((int(e.ne), rec[abs(int(e.ivl))], 1.0 if int(e.ivl) > 0 else -1.0)
                     for e in model.elements if abs(int(e.ivl)) in rec)

    @property
    def kin(self):
        """The kinematics of the ordinary coordinates (built when first asked: a model
        whose coordinates are all primary and unconstrained never needs it)."""
        if self._kin is None:
            self._kin = self.setup.kinematics(unknown=self.ordinary)
        return self._kin

    # -- where fpc(k) acts in the structure (thesis step 6) ------------------------------
    def _primary_slots(self, model):
        """(elastic element rows, slot columns, primary record) of the slots where each
        primary record's freedom npf sits on one of its listed elements, flat."""
        st = self.structure_step.structure
        pos = {int(i): k for k, i in enumerate(st.elastic)}
        index = self.setup.geom.element_index
        rows, cols, which, problems = [], [], [], []
        for i, p in enumerate(model.primaries):
            npf, before = int(p.npf), len(rows)
            for ne in p.elements:
                e = index.get(abs(int(ne)))
                k = pos.get(e) if e is not None else None
                if k is None:
                    continue
                for s, n in enumerate(st.N[k].tolist()):
                    if n == npf:
                        rows.append(k); cols.append(s); which.append(i)
            if len(rows) == before and self.formulation == "thesis":
                problems.append(Problem("primary", i + 1, "npf",
                                        f"no listed element ({', '.join(map(str, p.elements))}) "
                                        f"has freedom {p.npf}: the thesis formulation cannot "
                                        f"equate fpc({i + 1}) to an element load"))
        if problems:
            raise ModelError(problems)
        return np.array(rows, int), np.array(cols, int), np.array(which, int)

    def primary_loads(self, Pe):
        """(npc,) the loads on the listed elements at their primary freedom (eq. 37)."""
        if self._slots is None:
            self._slots = self._primary_slots(self.setup.model)
        rows, cols, which = self._slots
        return np.bincount(which, weights=Pe[rows, cols], minlength=self.n)

    # -- the thesis formulation (steps 2-7) --------------------------------------------------
    def thesis_accelerations(self, t, q, qd, qdd0, B, parts):
        st = self.structure_step.structure
        lv = self.structure_step.loads
        zero = np.zeros_like(q)
        usl = self.setup.uc.loads(t, q.copy(), qd.copy(), zero.copy())

        def element_loads(P, P_held):
            return st.solve(q, P, P_held, t=t)

        # P_g1: loads with the primary accelerations zero; P_I2 column by column (linear)
        sol0 = element_loads(*lv.assemble(t, q, qd, qdd0, usl))
        Pd1 = self.primary_loads(sol0.Pe[st.elastic])
        Pg, Hg = lv.assemble(t, q, zero, zero, None)
        Pd2 = np.empty((self.n, self.n))
        for k in range(self.n):
            P, H = lv.assemble(t, q, zero, B[:, k], None)
            Pd2[:, k] = self.primary_loads(element_loads(P - Pg, H - Hg).Pe[st.elastic])
        # a usl(npf) acts at the held freedom too: the support stands in for both loads
        fpc = parts["drives"][self.primary] + np.array(
            [usl.get(int(p.npf), 0.0) for p in self.setup.model.primaries])
        try:
            return np.linalg.solve(Pd2, fpc - Pd1)
        except np.linalg.LinAlgError:
            raise AnalysisFailure("the thesis formulation's matrix P_d2 (eq. 38) is singular: "
                                  "the element loads at the primary freedoms do not depend "
                                  "on every primary acceleration", time=t) from None

    # -- the right-hand side -------------------------------------------------------------------
    def state(self, t, y):
        acc = self.thesis_accelerations if self.formulation == "thesis" else None
        self.evaluations += 1
        return self.eom.evaluate(t, y[:self.n], y[self.n:2 * self.n], accelerations=acc)

    def rhs(self, t, y):
        """(qd_p, qdd_p, work rates); the last evaluation is kept for the output row."""
        if self._memo is not None and self._memo[0] == t and np.array_equal(self._memo[1], y):
            return self._memo[3]
        if self._free:
            # no ordinary coordinates: the lean path, no DynState (output() builds it)
            self.evaluations += 1
            n = self.n
            qdd_p, power = self.eom.free_accelerations(t, y[:n], y[n:2 * n])
            return np.concatenate([y[n:2 * n], qdd_p, [power, 0.0]])
        s = self.state(t, y)
        p = self.primary
        dy = np.concatenate([s.qd[p], s.qdd[p], [s.power_loads, s.power_constraints]])
        self._memo = (t, y.copy(), s, dy)
        return dy

    def output(self, t, y, structure=True):
        """The add_row keywords of one output step (the structure solve when asked)."""
        if self._free:
            s = self.state(t, y)
        else:
            self.rhs(t, y)
            s = self._memo[2]
        return s, self._row(t, y, s.q, s.qd, s.qdd, s.parts["drives"][self.primary],
                            structure)

    def compiled_output(self, compiled, t, y, structure=True):
        """(q, qd, qdd, add_row keywords) of one output step of the compiled path: the
        same row as :meth:`output` (every coordinate primary, the loads constant); the
        derivative and the energy come with the row from the compiled loop."""
        n, p, M = self.n, self.primary, self.eom.M
        dy, T, V = compiled.row_values(t, y)
        if self.eom.identity:         # the primaries are the coordinates in order
            q, qd, qdd = y[:n].copy(), y[n:2 * n].copy(), dy[n:2 * n].copy()
        else:
            q, qd, qdd = np.zeros(M), np.zeros(M), np.zeros(M)
            q[p], qd[p], qdd[p] = y[:n], y[n:2 * n], dy[n:2 * n]
        # the joints' kinematics from the compiled row: the structure and the row ask
        self.setup.geom.joint_kinematics(q, qd, qdd, joints=compiled.joint_terms(t, y))
        if self._drives is None:      # constant on this path
            # fpc(k) alone: the fixed user parts are usl = 0 plus fpc(k) on coordinate
            # k (validate: one record per k)
            self._drives = 0.0 + compiled.applied
        return q, qd, qdd, self._row(t, y, q, qd, qdd, self._drives.copy(), structure,
                                     energy=(T, V))

    def _row(self, t, y, q, qd, qdd, drives, structure, energy=None):
        """The add_row keywords of a state: energy, drives, axial drive loads, and the
        structure solve when asked (:func:`solve` asks :meth:`structure_rows` for a
        chunk of rows instead); ``energy`` (T, V) when the caller has it."""
        n = self.n
        T, V = self.eom.energy(q, qd, qdd) if energy is None else energy
        row = dict(energy=[T, V, y[2 * n], y[2 * n + 1], T + V - y[2 * n] - y[-1]],
                   drives=drives)
        if self._axial:
            row["axial_drive_loads"] = [-sign * drives[i] for _, i, sign in self._axial]
        if structure:
            row.update(self._structure_row(t, q, qd, qdd))
        return row

    def _structure_row(self, t, q, qd, qdd):
        return self.structure_rows([t], [q], [qd], [qdd])[0]

    def structure_rows(self, times, Q, Qd, Qdd, joints=None) -> list:
        """The structure's add_row keywords of K output states (``{}`` each once the
        structure has failed; ``joints``: their joint kinematics, when known).  Solved at
        once; when that fails, state by state, so the rows before the first failing
        state have theirs and the warning names it."""
        if not self.structure_ok:
            return [{} for _ in times]
        try:
            rows = self.structure_step.rows(times, Q, Qd, Qdd, joints)
        except AnalysisFailure as exc:
            if len(times) > 1:        # which state: one at a time, as one row would
                return [self._structure_row(*state) for state in zip(times, Q, Qd, Qdd)]
            # the motion does not need the structure: say why it is missing, go on
            self.structure_ok = False
            self.setup.uc.warnings.append(
                f"no structure output from t = {times[0]:g} on: {exc}")
            return [{}]
        elastic = self.structure_step.structure.elastic
        for row in rows:
            row["primary_loads"] = self.primary_loads(row["element_loads"][elastic])
        return rows

    def compiled_integrator(self):
        """The tree-dop853 accelerator's integrator (:mod:`dames_core.accel.tree`) when
        the registry chooses it for this run, else None."""
        asm, opts = self.setup.assembly, self.setup.opts
        if not accel.choose("tree-dop853", asm, opts, self.eom):
            return None
        return tree.integrator(asm, self.eom)

    def initial_state(self, model):
        q0 = np.array(model.initial_coordinates(), dtype=float)
        qd_p = np.array([float(p.tiv) for p in model.primaries])
        return np.concatenate([q0[self.primary], qd_p, [0.0, 0.0]]), q0

    def label(self, b, model):
        self.structure_step.label(b)
        for name, labels in self._labels(model):
            b.extra_labels[name] = list(labels)

    def _labels(self, model) -> tuple:
        """((extra, its column names), ...) of the forward rows: the topology's (the
        numbers as int(): a plan's key compares them by value)."""
        prims = [(int(p.k), int(p.npf), [int(ne) for ne in p.elements])
                 for p in model.primaries]
        return (("energy", tuple(ENERGY_LABELS)),
                ("drives", tuple(f"fpc({i}) on phi{k} at freedom {npf}"
                                 for i, (k, npf, _) in enumerate(prims, start=1))),
                ("axial_drive_loads", tuple(f"N e{ne} (phi{prims[i][0]})"
                                            for ne, i, _ in self._axial)),
                ("primary_loads", tuple(
                    f"P at freedom {npf} of element(s) {', '.join(map(str, listed))}"
                    for _, npf, listed in prims)))


def solve(assembly, opts):
    setup = Setup(assembly, opts, kind="forward")
    model = setup.model
    fwd = Forward(setup)
    times = time_grid(model)
    b = setup.builder(len(times))
    fwd.label(b, model)
    y0, q0 = fwd.initial_state(model)
    fwd.eom.q_last = q0
    integrator = opts.get("integrator", "adaptive")
    b.info.update(integrator=integrator, formulation=fwd.formulation,
                  method=opts.get("method") if integrator == "adaptive"
                  else IMPLICIT.get(integrator))
    residual = 0.0
    every, last = b.every, len(times) - 1
    method = opts.get("method", "DOP853")
    rtol, atol = float(opts.get("rtol", 1e-10)), float(opts.get("atol", 1e-10))
    compiled = fwd.compiled_integrator()
    b.info["compiled"] = compiled is not None
    if compiled is not None:
        accel.record(b.info, "tree-dop853")
    # rows wait here until a chunk's structure is solved at once: (step, t, q, qd, qdd,
    # row, whether it has a structure solve, its joint kinematics); added in order, each
    # with its progress
    pending = []
    geom = setup.geom

    def add_pending():
        kept = [p for p in pending if p[6]]
        try:
            solved = iter(fwd.structure_rows(*zip(*(p[1:5] for p in kept)),
                                             joints=[p[7] for p in kept])) if kept else None
        except Exception:   # (a row's #usload failed: row by row, it fails where it would)
            solved = None
        rows = list(pending)
        pending.clear()
        for step, t, q, qd, qdd, row, keep, joints in rows:
            if keep:
                row.update(next(solved) if solved is not None
                           else fwd._structure_row(t, q, qd, qdd))
            # the joints' kinematics the row computed, for add_row (geometry keeps the
            # last state's: given, not computed again)
            geom.joint_kinematics(q, qd, qdd, joints=np.concatenate(joints, axis=-1))
            setup.add_row(b, t, q, qd, qdd, **row)
            yield step, t

    with keeping_partial(b):
        if compiled is not None:
            gen = compiled.integrate(times, y0, rtol, atol)
        else:
            gen = integrate(fwd.rhs, times, y0, integrator=integrator, n=fwd.n,
                            method=method, rtol=rtol, atol=atol)
        try:
            for step, (t, y) in enumerate(gen):
                # rows that output_every drops need no structure solve (the last is kept)
                keep = step % every == 0 or step == last
                if compiled is not None:
                    q, qd, qdd, row = fwd.compiled_output(compiled, t, y, structure=False)
                else:
                    s, row = fwd.output(t, y, structure=False)
                    q, qd, qdd = s.q, s.qd, s.qdd
                # no constraints on the compiled path: #uscons runs only when it reads
                # the state (it may fail there, as on the numpy path)
                if compiled is None or not setup.uc.constant("uscons"):
                    F, _, _ = setup.system.evaluate(t, q.copy(), qd.copy())
                    residual = max(residual, float(np.abs(F).max(initial=0.0)))
                q, qd, qdd = q.copy(), qd.copy(), qdd.copy()
                # (the row's energy asked for them at this state: kept by geometry)
                joints = geom.joint_kinematics(q, qd, qdd)
                pending.append((step, t, q, qd, qdd, row, keep, joints))
                if len(pending) == ROW_CHUNK or step == last:
                    for done, t_done in add_pending():
                        yield setup.progress(done + 1, len(times), t_done)
        except IntegrationError as exc:
            for _ in add_pending():   # the rows before the failure, as they came
                pass
            raise AnalysisFailure(str(exc), time=exc.t) from None
        except (AnalysisFailure, EvaluationError):
            for _ in add_pending():
                pass
            raise
    b.info.update(evaluations=fwd.evaluations + (compiled.evaluations if compiled else 0),
                  max_constraint_residual=residual)
    return fwd.structure_step.finish(b)
