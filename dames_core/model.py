"""The thesis's input records (chapter IV, section 4.1) as typed classes.

Field names are the thesis's own (``nel``, ``cl``, ``ivl`` ...).  Numbers of
elements, joints, coordinates and freedoms are 1-based, as in the thesis.  A signed
coordinate number (``ivl``, ``ialv``, ``igiv``, ``igtv``) means ``constant + sign *
phi[|n|]``; 0 means no varying part.  Angles ``alc``, ``gic``, ``gtc`` are in
degrees, coordinates that are angles in radians.

The record schema is declared here once: each field of a record is made by
:func:`number` (a setting by :func:`option`), which keeps its kind, unit and meaning
as a :class:`Number` in the field's metadata.  The :func:`record` decorator derives
from them the class's ``SCHEMA`` (its deck fields, in deck order), ``ATTRIBUTES``
(one per dataclass attribute), ``FIELDS`` and ``INTEGER_FIELDS``; the deck and
project readers and writers, the GUI's columns and validate's type checks all read
them.

The model is plain data: no derived state is cached here, so an editor may
change any field at any time.  Derived structures (index arrays, freedom roles)
are built by the analyses from a model snapshot.
"""
from __future__ import annotations

import copy
import functools
from dataclasses import asdict, dataclass, field, fields, replace
from operator import attrgetter

ANALYSIS_NAMES = {
    0: "kinematic analysis",
    1: "dynamic analysis",
    2: "static analysis",
    3: "static equilibrium position analysis",
}

# -- the schema ----------------------------------------------------------------------------

#: kinds of a record field: an integer; a count (an integer 0.. that sizes the model);
#: a real number; a list of signed integers (the deck writes its count first)
INT, COUNT, REAL, INTS = "int", "count", "real", "ints"
#: the further kinds of a setting
BOOL, TEXT, OBJECT = "bool", "text", "object"
INTEGRAL_KINDS = (INT, COUNT, INTS)

UNIT_SYSTEMS = ("SI", "IPS")
#: unit name -> its unit in each of UNIT_SYSTEMS (labels only: DAMES never converts
#: values, as in the thesis: the user keeps them consistent)
UNITS = {
    "length": ("m", "in"),
    "time": ("s", "s"),
    "angle_deg": ("degrees", "degrees"),
    "coordinate": ("rad or m", "rad or in"),         # a coordinate: an angle or a length
    "velocity": ("rad/s or m/s", "rad/s or in/s"),   # a coordinate's rate
    "acceleration": ("m/s²", "in/s²"),
    "mass": ("kg", "lbf·s²/in"),
    "inertia": ("kg·m²", "lbf·s²·in"),
    "modulus": ("N/m²", "psi"),
    "area": ("m²", "in²"),
    "second_moment": ("m⁴", "in⁴"),
    "density": ("kg/m", "lbf·s²/in²"),
    "angle": ("rad", "rad"),
    "force": ("N", "lbf"),
    "moment": ("N·m", "lbf·in"),
    "energy": ("J", "lbf·in"),
}


def unit_text(unit: str | None, system: str = "SI") -> str:
    """The unit of a unit name in a unit system ('' for a pure number; SI for a system
    DAMES does not know)."""
    if not unit:
        return ""
    return UNITS[unit][UNIT_SYSTEMS.index(system) if system in UNIT_SYSTEMS else 0]


_SPEC = "dames"   # the key of a field's Number in its metadata


@dataclass(frozen=True)
class Number:
    """One field of a record as the thesis declares it (or one setting).

    ``name`` is the thesis's: the deck's, the GUI column's and a
    :class:`~dames_core.errors.Problem`'s field; ``attr`` the record attribute that
    holds it, ``index`` its place when that attribute is a tuple (``Element.N`` holds
    N1..N6).  A list (kind INTS) is one field; the deck writes its count, named
    ``count``, before it.
    """

    kind: str                  # INT, COUNT, REAL or INTS; a setting also BOOL, TEXT, OBJECT
    meaning: str               # what the thesis says it is
    unit: str | None = None    # a key of UNITS; None: a pure number
    name: str = ""
    attr: str = ""
    index: int | None = None
    count: str | None = None   # INTS: the thesis's name of its count ('nle')
    parts: tuple = ()          # a tuple attribute: the Numbers of its places, in order
    #: a value a design sweep may change on the same topology (a length, a mass); every
    #: other field is topology (dames_core.assembly.topology_of)
    value: bool = False

    @property
    def integral(self) -> bool:
        return self.kind in INTEGRAL_KINDS

    def get(self, rec):
        value = getattr(rec, self.attr)
        return value if self.index is None else value[self.index]

    def set(self, rec, value) -> None:
        if self.index is None:
            setattr(rec, self.attr, value)
        else:
            places = list(getattr(rec, self.attr))
            places[self.index] = value
            setattr(rec, self.attr, tuple(places))


def number(kind: str, meaning: str, unit: str | None = None, *, name: str | None = None,
           count: str | None = None, parts: tuple = (), value: bool = False):
    """A record field of the schema (default 0, 0.0 or an empty list).  ``name``: the
    thesis's, when the attribute's differs; ``count``: the name of a list's count;
    ``parts``: a tuple field's places, (name, meaning) each, all of ``kind``;
    ``value``: a value, not topology (:attr:`Number.value`)."""
    spec = Number(kind, meaning, unit, name or "", count=count,
                  parts=tuple(Number(kind, m, unit, n) for n, m in parts), value=value)
    if kind == INTS:
        return field(default_factory=list, metadata={_SPEC: spec})
    default = 0.0 if kind == REAL else 0
    return field(default=(default,) * len(parts) if parts else default, metadata={_SPEC: spec})


def option(kind: str, default, meaning: str):
    """A setting of the schema; ``default`` of an OBJECT is its factory."""
    spec = Number(kind, meaning)
    if kind == OBJECT:
        return field(default_factory=default, metadata={_SPEC: spec})
    return field(default=default, metadata={_SPEC: spec})


def record(name: str | None = None, number_attr: str | None = None):
    """Make a class of :func:`number` (or :func:`option`) fields a dataclass and derive
    its schema: ``RECORD`` (the record's name in a Problem), ``NUMBER`` (the attribute
    that numbers its records; None: they are numbered by position), ``ATTRIBUTES``,
    ``SCHEMA``, ``FIELDS`` (the SCHEMA's names) and ``INTEGER_FIELDS``."""
    def make(cls):
        cls = dataclass(cls)
        attributes = []
        for f in fields(cls):
            if _SPEC not in f.metadata:
                raise TypeError(f"{cls.__name__}.{f.name} is not declared with number()")
            spec = f.metadata[_SPEC]
            parts = tuple(replace(p, attr=f.name, index=i) for i, p in enumerate(spec.parts))
            attributes.append(replace(spec, name=spec.name or f.name, attr=f.name, parts=parts))
        cls.RECORD, cls.NUMBER = name, number_attr
        cls.ATTRIBUTES = tuple(attributes)
        cls.SCHEMA = tuple(p for a in attributes for p in (a.parts or (a,)))
        cls.FIELDS = tuple(n.name for n in cls.SCHEMA)
        cls.INTEGER_FIELDS = tuple(n.name for n in cls.SCHEMA if n.integral)
        return cls
    return make


def from_fields(cls, values):
    """A record of ``cls`` from the values of its SCHEMA, in order (a list's as a list)."""
    kwargs = {}
    for n, v in zip(cls.SCHEMA, values):
        if n.index is None:
            kwargs[n.attr] = v
        else:
            kwargs[n.attr] = kwargs.get(n.attr, ()) + (v,)
    return cls(**kwargs)


# -- the records ---------------------------------------------------------------------------

_SIGNED = "signed coordinate number of the varying part (0: none; -k: minus phi k)"


@record("characteristic")
class Characteristic:
    """The characteristic data (thesis 4.1.1), 12 numbers."""

    nel: int = number(COUNT, "number of elements")
    nl: int = number(COUNT, "number of independent closed loops")
    nco: int = number(COUNT, "number of varying coordinates (M)")
    nj: int = number(COUNT, "number of joints")
    dt: float = number(REAL, "time increment", "time", value=True)
    tt: float = number(REAL, "total time of the analysis", "time", value=True)
    kd: int = number(INT, "analysis: 0 kinematic, 1 dynamic, 2 static, 3 static equilibrium")
    # informative only: DAMES never reads it (docs/theory.md)
    ntf: int = number(COUNT, "number of elastic freedoms (Np)")
    gr: float = number(REAL, "local acceleration of gravity (acts in -y)", "acceleration", value=True)
    el: float = number(REAL, "modulus of elasticity E", "modulus", value=True)
    nvm: int = number(COUNT, "number of variable masses")
    npc: int = number(COUNT, "number of primary coordinates")


def _freedom(i: int) -> tuple:
    end = "initial" if i <= 3 else "terminal"
    return f"N{i}", f"global freedom number N{i} (rotation, x', y' at the {end} end)"


@record("element", "ne")
class Element:
    """One line element (thesis 4.1.2), 19 numbers."""

    ne: int = number(INT, "element number")
    cl: float = number(REAL, "constant component of length", "length", value=True)
    ivl: int = number(INT, "length: " + _SIGNED)
    alc: float = number(REAL, "constant component of orientation", "angle_deg", value=True)
    ialv: int = number(INT, "orientation: " + _SIGNED)
    nii: int = number(INT, "number of the initial joint")
    nti: int = number(INT, "number of the terminal joint")
    N: tuple = number(INT, "global freedom numbers N1..N6 (rotation, x', y' at each end)",
                      parts=tuple(_freedom(i) for i in range(1, 7)))
    gic: float = number(REAL, "constant orientation of the initial joint's freedom axes",
                        "angle_deg")
    igiv: int = number(INT, "initial freedom axes: " + _SIGNED)
    gtc: float = number(REAL, "constant orientation of the terminal joint's freedom axes",
                        "angle_deg")
    igtv: int = number(INT, "terminal freedom axes: " + _SIGNED)
    ar: float = number(REAL, "cross-section area (0 with ami = 0: a virtual element)", "area", value=True)
    ami: float = number(REAL, "cross-section area moment of inertia", "second_moment", value=True)

    @property
    def is_virtual(self) -> bool:
        """A virtual element (area and inertia 0) has no part in the structure."""
        return self.ar == 0 and self.ami == 0

    def values(self) -> list:
        """The 19 numbers in deck order."""
        return [n.get(self) for n in self.SCHEMA]

    @classmethod
    def from_values(cls, v) -> "Element":
        return from_fields(cls, v)


@record("loop", "ln")
class Loop:
    """A closed loop (thesis 4.1.3): ``ln`` and the signed elements traced clockwise."""

    ln: int = number(INT, "loop number")
    elements: list = number(INTS, "elements of the loop traced clockwise, e.g. '1 2 -7' "
                                  "(negative: traced against the element's direction)",
                            name="lpe", count="nle")

    @property
    def nle(self) -> int:
        """number of elements in the loop"""
        return len(self.elements)


@record("joint", "jn")
class Joint:
    """A joint (thesis 4.1.4): lumped inertia and the element path from the origin."""

    jn: int = number(INT, "joint number")
    xma: float = number(REAL, "mass lumped at the joint", "mass", value=True)
    xmoi: float = number(REAL, "mass moment of inertia lumped at the joint", "inertia", value=True)
    path: list = number(INTS, "elements of the path from the origin to the joint, e.g. '1 2' "
                              "(negative: against the element's direction; empty: at the "
                              "origin)", name="mpe", count="npe")

    @property
    def npe(self) -> int:
        """number of elements in the path"""
        return len(self.path)


@record("variable mass")
class VariableMass:
    """A variable mass (thesis 4.1.5, chapter II step 8); numbered by its position."""

    mnv: int = number(INT, "joint at which the variable mass is lumped")
    im1: int = number(INT, "element on one side of the variable mass")
    im2: int = number(INT, "element on the other side of the variable mass")
    den: float = number(REAL, "linear density of the moving slider path", "density", value=True)


@record("primary", "k")
class PrimaryCoordinate:
    """A primary coordinate (thesis 4.1.6)."""

    k: int = number(INT, "number of the primary coordinate")
    ti: float = number(REAL, "its initial position", "coordinate", value=True)
    tiv: float = number(REAL, "its initial velocity", "velocity", value=True)
    npf: int = number(INT, "global freedom of its driving force or torque")
    elements: list = number(INTS, "elements joined at that freedom, e.g. '1 4'",
                            name="nedec", count="nedc")

    @property
    def nedc(self) -> int:
        """number of elements associated with the primary coordinate"""
        return len(self.elements)


#: an initial estimate (Model.estimates, thesis 4.1.7): one number each, no record class;
#: a Problem names the i-th ``estimate(i)``
ESTIMATE = Number(REAL, "initial estimate of an ordinary coordinate (the coordinates not "
                        "named by a primary record, in order)", "coordinate", "phi",
                  "estimates")

#: the Model's record lists, in deck order: attribute -> (record class, the
#: characteristic field that counts its records)
RECORD_LISTS = {"elements": (Element, "nel"), "loops": (Loop, "nl"), "joints": (Joint, "nj"),
                "variable_masses": (VariableMass, "nvm"),
                "primaries": (PrimaryCoordinate, "npc")}

SECTION_NAMES = ("uscons", "usload", "drive")


@dataclass
class CodeSections:
    """The three code sections in the DAMES expression language (thesis 4.2)."""

    uscons: str = ""   #: constraints: ntc nsc tc ptc pttc dptc dpttc sc psc dpsc
    usload: str = ""   #: external loads usl(i)
    drive: str = ""    #: known driving loads fpc(i)

    def get(self, name: str) -> str:
        return getattr(self, name.lstrip("#"))


@record()
class Settings:
    """Project settings that are not thesis data (kept in the project file)."""

    units: str = option(TEXT, "SI", "'SI' or 'IPS' (labels only; values are not converted)")
    derive: bool = option(BOOL, True, "derive missing ptc/pttc/dptc/dpttc/psc/dpsc with sympy")
    check_derivatives: bool = option(BOOL, True, "compare hand-written derivatives with "
                                                 "derived ones")
    tolerance: float = option(REAL, 1e-10, "Newton tolerance on the correction (and residual)")
    max_iterations: int = option(INT, 50, "Newton iteration limit per step")
    integrator: str = option(TEXT, "adaptive", "forward dynamics: 'adaptive', 'rk4', "
                                                "'thesis', 'radau' or 'bdf' (stiff models)")
    method: str = option(TEXT, "DOP853", "solve_ivp method for 'adaptive'")
    rtol: float = option(REAL, 1e-10, "relative tolerance of the 'adaptive' integrator")
    atol: float = option(REAL, 1e-10, "absolute tolerance of the 'adaptive' integrator")
    formulation: str = option(TEXT, "reduced", "forward dynamics: 'reduced' or 'thesis'")
    equilibrium_derivatives: str = option(
        TEXT, "exact", "equilibrium (kd = 3): 'exact' Jacobian of D, or 'thesis' (sixth-order "
                       "differences)")
    equilibrium_line_search: bool = option(BOOL, True, "backtrack on |D| so sketched guesses "
                                                       "converge")
    output_every: int = option(INT, 1, "keep every N-th output step (and the last) in the "
                                       "results: long runs in little memory")
    modes: int = option(INT, 0, "natural frequencies and mode shapes at every output step: "
                                "how many (0: none; issue 19)")
    quasi_static_ratio: float = option(REAL, 5.0, "warn when the first natural frequency is "
                                                  "below this times the motion's highest")
    gui: dict = option(OBJECT, dict, "window layout, chosen curves ...")


@functools.lru_cache(maxsize=8)
def run_option_fields(cls) -> tuple:
    """The run options a settings class holds, its fields but the GUI layout, and a
    getter of their values as a tuple (one reading of the class's fields)."""
    names = tuple(f.name for f in fields(cls) if f.name != "gui")
    get = attrgetter(*names)
    return names, get if len(names) > 1 else lambda settings: (get(settings),)


@dataclass
class Model:
    """A whole DAMES model: the thesis's records, the code, and project settings."""

    title: str = ""
    char: Characteristic = field(default_factory=Characteristic)
    elements: list = field(default_factory=list)         # list[Element]
    loops: list = field(default_factory=list)            # list[Loop]
    joints: list = field(default_factory=list)           # list[Joint]
    variable_masses: list = field(default_factory=list)  # list[VariableMass]
    primaries: list = field(default_factory=list)        # list[PrimaryCoordinate]
    estimates: list = field(default_factory=list)        # phi1..phi(nco-npc)
    code: CodeSections = field(default_factory=CodeSections)
    settings: Settings = field(default_factory=Settings)
    source: str | None = None   # the file it was loaded from, if any (not saved)
    #: the gr that settings.units was inferred from, when the file read stored no unit
    #: system (a deck never does: dames_core.io.deck.infer_units); None when the file
    #: stored it or the model was made here.  Not saved, not compared.
    units_inferred_from: float | None = field(default=None, compare=False, repr=False)
    comments: str = ""          # free text / the deck's header comments (kept on round trip)
    #: where each record field stood in the deck it was read from, (record, number,
    #: field) -> (line, column), 1-based (field None: the record's first number); the
    #: names are those of :class:`~dames_core.errors.Problem` (number: the record's
    #: NUMBER as read, the position of a variable mass; 'lpe(2)', 'nle' ...).  Not saved.
    #: A mapping: a deck's is an immutable :class:`~dames_core.io.deck.DeckLocations`.
    locations: dict = field(default_factory=dict, compare=False, repr=False)
    #: the mechanism description the records were built from
    #: (:class:`dames_core.mechanism.Mechanism`: its data, the names of the points,
    #: coordinates and drivers), None for a model of records alone
    mechanism: object = field(default=None, repr=False)

    # -- convenient views -------------------------------------------------------------
    @property
    def M(self) -> int:
        """Number of varying coordinates."""
        return self.char.nco

    @property
    def kind(self) -> str:
        """'kinematic', 'inverse', 'forward', 'static' or 'equilibrium'."""
        kd = self.char.kd
        if kd == 0:
            return "kinematic"
        if kd == 1:
            return "forward" if self.char.npc > 0 else "inverse"
        if kd == 2:
            return "static"
        if kd == 3:
            return "equilibrium"
        return f"unknown (kd = {kd})"

    def element(self, ne: int) -> Element:
        """The element numbered ``ne`` (records are kept in number order)."""
        for e in self.elements:
            if e.ne == ne:
                return e
        raise KeyError(ne)

    def joint(self, jn: int) -> Joint:
        for j in self.joints:
            if j.jn == jn:
                return j
        raise KeyError(jn)

    def initial_coordinates(self) -> list:
        """phi1..phiM at the start: estimates for ordinary, ti for primary coordinates.

        The ordinary coordinates are those not named by a primary record, in order
        (the thesis numbers the primaries last, but Example 7 does not need that).
        """
        M = self.M
        phi = [0.0] * M
        prim = {p.k: p for p in self.primaries}
        est = iter(self.estimates)
        for k in range(1, M + 1):
            if k in prim:
                phi[k - 1] = float(prim[k].ti)
            else:
                phi[k - 1] = float(next(est, 0.0))
        return phi

    def initial_velocities(self) -> list:
        """phi-dot at the start: tiv for primary coordinates, 0 for the ordinary ones
        (the constraints' velocity solve gives those)."""
        phid = [0.0] * self.M
        for p in self.primaries:
            if 1 <= p.k <= self.M and p.k == int(p.k):   # validate() reports the others
                phid[int(p.k) - 1] = float(p.tiv)
        return phid

    def copy(self) -> "Model":
        return copy.deepcopy(self)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("source", None)
        d.pop("locations", None)
        d.pop("mechanism", None)
        d.pop("units_inferred_from", None)
        return d
