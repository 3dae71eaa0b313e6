"""The one step between a model and a run: ``prepare(model) -> (problems, Assembly)``.

``prepare`` checks the model (every problem at once, :mod:`dames_core.validate`) and,
when it has no error, builds an immutable :class:`Assembly` from what the checks
built: a snapshot of the model, its geometry, the freedom roles, the compiled code
sections and the #uscons counts.  Every analysis starts from an Assembly
(:func:`dames_core.api.run` prepares a Model for you).

What the topology alone decides (the index arrays, the freedom roles, the sections,
the topology checks' verdict and warnings) is the Assembly's :class:`Topology`,
shared by :meth:`Assembly.with_values`: a design sweep, the editor's live check or a
re-run changes values (a length, a mass, a stiffness, a time step) and keeps the
topology, so only the values are checked and only the value arrays built again.

Two models have the same topology when :func:`topology_of` gives equal values: every
field of every record except those the schema declares values (``number(...,
value=True)`` in :mod:`dames_core.model`, collected in :data:`VALUE_FIELDS`).  A new
field is topology until it is declared a value, so a forgotten declaration costs a
full prepare, never a stale part.
"""
from __future__ import annotations

import copy
import functools
from collections import deque
from dataclasses import dataclass, fields
from itertools import chain, repeat
from operator import itemgetter

import numpy as np

from . import collector
from .constraints import ConstraintSystem
from .errors import ModelError, Problem
from .freedoms import FreedomRoles
from .geometry import Geometry, GeometryIndex
from .inertia import MassModel
from .kinematics import Kinematics
from .lang.usercode import UserCode, counts_are_fixed
from .model import (Characteristic, Element, Joint, Loop, Model, PrimaryCoordinate,
                    VariableMass)
from .structure import Structure
from .structure_loads import LoadVector
from .validate import check

#: the record fields a value sweep may change, declared in the schema (Number.value); the
#: rest of a record is its topology.  ar and ami are values, but whether each is zero (a
#: virtual element) is topology.  The estimates, the settings, the title and the
#: comments are values too.
VALUE_FIELDS = {cls: frozenset(a.attr for a in cls.ATTRIBUTES if a.value)
                for cls in (Characteristic, Element, Loop, Joint, VariableMass,
                            PrimaryCoordinate)}


@functools.lru_cache(maxsize=None)
def _topology_fields(cls) -> tuple:
    values = VALUE_FIELDS.get(cls, frozenset())
    return tuple(f.name for f in fields(cls) if f.name not in values)


def _record_topology(records) -> tuple:
    out = []
    for rec in records:
        names = _topology_fields(type(rec))
        out.append((type(rec), *(_frozen(getattr(rec, n)) for n in names)))
    return tuple(out)


def _frozen(value):
    return tuple(value) if isinstance(value, list) else value


def topology_of(model: Model) -> tuple:
    """The model's topology, comparable with ``==`` (numbers by value: 2.0 is 2): every
    record's fields but its values (:data:`VALUE_FIELDS`), which elements have ar or
    ami 0, the number of estimates and the code sections' text."""
    zero = tuple((e.ar == 0, e.ami == 0) for e in model.elements)
    return (_record_topology([model.char]), _record_topology(model.elements), zero,
            _record_topology(model.loops), _record_topology(model.joints),
            _record_topology(model.variable_masses), _record_topology(model.primaries),
            len(model.estimates), (model.code.uscons, model.code.usload, model.code.drive))


def _values_need_topology_checks(model: Model) -> bool:
    """Whether the topology checks would report a value of ``model``: a negative ar,
    ami, xma, xmoi or den, or an element with only one of ar and ami zero (their
    messages show the values, so they are not a topology's)."""
    try:
        return any(e.ar < 0 or e.ami < 0 or (e.ar == 0) != (e.ami == 0)
                   for e in model.elements) or \
            any(j.xma < 0 or j.xmoi < 0 for j in model.joints) or \
            any(v.den < 0 for v in model.variable_masses)
    except TypeError:   # a value that is no number: the checks say so
        return True


def snapshot(model: Model) -> Model:
    """A copy of ``model`` that later edits of it cannot reach: each record copied
    (their fields are numbers, strings and tuples, or lists that are copied too)."""
    m = copy.copy(model)
    m.char, m.code = _copied(model.char), _copied(model.code)
    m.elements, m.loops, m.joints = (_records(model.elements), _records(model.loops),
                                     _records(model.joints))
    m.variable_masses, m.primaries = _records(model.variable_masses), _records(model.primaries)
    m.estimates = list(model.estimates)
    m.settings = _copied(model.settings)
    m.settings.gui = copy.deepcopy(model.settings.gui)   # (the window layout: nested)
    m.locations = copy.copy(model.locations)   # (a deck's are immutable: shared)
    return m


def _copied(rec):
    """A record with its own attributes (a list attribute copied)."""
    return _records([rec])[0]


def _records(records) -> list:
    """Each record copied with its own attributes (a list attribute copied too), an
    attribute of all the records at a time: the records' fields are data only, so no
    constructor or __reduce__ is needed (a frame's 1e5 records)."""
    if not records:
        return []
    with collector.paused():   # (1e5 objects, no cycles)
        attrs = list(map(dict.copy, map(vars, records)))
        if list in set(map(type, chain.from_iterable(map(dict.values, attrs)))):
            _copy_lists(attrs)
        new = list(map(object.__new__, map(type, records)))
        deque(map(setattr, new, repeat("__dict__"), attrs), 0)
    return new


def _copy_lists(attrs: list) -> None:
    """Each list among the values of the records' attribute dicts ``attrs`` replaced by
    a copy: an attribute of all the records at a time when they have the same ones."""
    names = list(attrs[0])
    if set(map(len, attrs)) == {len(names)}:
        try:
            for name in names:
                column = list(map(itemgetter(name), attrs))
                if list in set(map(type, column)):
                    copies = [v.copy() if type(v) is list else v for v in column]
                    deque(map(dict.__setitem__, attrs, repeat(name), copies), 0)
            return
        except KeyError:   # records with other attributes: one by one (copies again)
            pass
    for d in attrs:
        for name, value in d.items():
            if type(value) is list:
                d[name] = value.copy()


class Topology:
    """What a model's topology alone decides, built once and shared, read-only, by
    every Assembly of that topology.

    The structure's, the masses' and the loads' index arrays are built by the first
    run that needs them (a kinematic run never does) and kept here for the others;
    each is the same whichever Assembly of the topology builds it."""

    def __init__(self, model: Model, roles: FreedomRoles, grouped, warnings: tuple,
                 sections: dict | None, geometry_index: GeometryIndex):
        self._model = model          # a snapshot: its topology is this one's
        self.roles = roles
        self.grouped = grouped       # the freedom checks' table (validate)
        self.warnings = warnings     # the topology checks' warnings
        self.sections = sections     # the compiled code sections
        self.geometry_index = geometry_index
        #: (ntc, nsc) when #uscons gives them whatever the values, else None
        self.fixed_counts = None
        self.structure_index = None  # Structure.index, once a run built one
        self.mass_index = None       # MassModel.index
        self.load_index = None       # LoadVector.index

    @functools.cached_property
    def key(self) -> tuple:
        """:func:`topology_of` the model it was built from."""
        return topology_of(self._model)


@dataclass(frozen=True, eq=False)
class Assembly:
    """A checked model, ready to run: its snapshot, the topology's shared parts and
    the value arrays of this model.  Immutable: a changed model is prepared again, or
    given to :meth:`with_values`."""

    model: Model                 #: the snapshot the run reads (later edits do not reach it)
    topology: Topology
    geometry: Geometry           #: element values over the topology's index arrays
    counts: tuple | None         #: (ntc, nsc) of #uscons at the initial state (None: kd 2)
    warnings: tuple              #: the problems prepare found, all warnings

    @property
    def roles(self) -> FreedomRoles:
        return self.topology.roles

    def __reduce__(self):
        # pickled as its model (another process, a Dask worker, prepares it again: the
        # compiled sections are code of this process)
        return _prepared_again, (self.model,)

    @property
    def kind(self) -> str:
        return self.model.kind

    def usercode(self, derive: bool = True, check: bool = True) -> UserCode:
        """The code sections of one run (a UserCode keeps a run's warnings and checks)."""
        return UserCode(self.model, self.topology.sections, derive=derive, check=check,
                        counts=self.counts)

    def structure(self) -> Structure:
        """The line-element structure of this model, on the topology's index arrays."""
        top = self.topology
        st = Structure(self.model, self.geometry, self.roles, index=top.structure_index)
        top.structure_index = st.index
        return st

    def masses(self) -> MassModel:
        """The lumped and variable masses of this model."""
        top = self.topology
        m = MassModel(self.model, self.geometry, index=top.mass_index)
        top.mass_index = m.index
        return m

    def loads(self, structure: Structure, masses: MassModel) -> LoadVector:
        """The load vector of ``structure`` (this Assembly's) with ``masses``."""
        top = self.topology
        lv = LoadVector(self.model, structure, masses, index=top.load_index)
        top.load_index = lv.index
        return lv

    def start_position(self) -> np.ndarray:
        """phi at t = 0 as a run starts: the ordinary coordinates solved from the
        estimates, the primary ones held at their ti (AnalysisFailure or
        EvaluationError when the mechanism cannot be assembled there)."""
        s = self.model.settings
        system = ConstraintSystem(self.model, self.usercode(derive=False, check=False),
                                  self.geometry)
        q0 = np.array(self.model.initial_coordinates(), dtype=float)
        if not system.m:   # nothing to solve (a frame): no derivatives either (sympy's
            return q0      # import, the desktop program's first picture of a model)
        if s.derive:
            system = ConstraintSystem(self.model, self.usercode(derive=True, check=False),
                                      self.geometry)
        primary = {int(p.k) - 1 for p in self.model.primaries}
        kin = Kinematics(system, [k for k in range(self.geometry.M) if k not in primary],
                         tolerance=s.tolerance, max_iterations=s.max_iterations)
        kin.check_counts()
        return kin.solve_position(0.0, q0)[0]

    def with_values(self, model: Model) -> tuple[list[Problem], Assembly | None]:
        """:func:`prepare` of ``model``, sharing this Assembly's topology when ``model``
        has it (then only the checks that read values run); of another topology, a
        full prepare."""
        if _values_need_topology_checks(model) or topology_of(model) != self.topology.key:
            return prepare(model)
        return _assemble(snapshot(model), self.topology)


def _prepared_again(model: Model) -> Assembly:
    problems, assembly = prepare(model)
    if assembly is None:   # (a model that was prepared without error once)
        raise ModelError([p for p in problems if p.severity == "error"])
    return assembly


def prepare(model: Model) -> tuple[list[Problem], Assembly | None]:
    """Check ``model``: (every problem, warnings included; its Assembly, or None when a
    problem is an error).  A problem of a deck's record has the deck's line and column
    of that field."""
    return _assemble(snapshot(model), None)


def _assemble(model: Model, topology: Topology | None):
    found = check(model, topology)
    problems = found.problems
    if found.errors:
        return problems, None
    if topology is None:
        topology = Topology(model, found.roles, found.grouped, found.topology_warnings,
                            found.sections, found.geometry.index)
        if found.counts is not None and counts_are_fixed(found.sections):
            topology.fixed_counts = found.counts
    return problems, Assembly(model, topology, found.geometry, found.counts,
                              tuple(problems))
