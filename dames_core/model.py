"""The thesis's input records (chapter IV, section 4.1) as typed classes.

Field names are the thesis's own (``nel``, ``cl``, ``ivl`` ...); each docstring
says what the thesis calls it.  Numbers of elements, joints, coordinates and
freedoms are 1-based, as in the thesis.  A signed coordinate number (``ivl``,
``ialv``, ``igiv``, ``igtv``) means ``constant + sign * phi[|n|]``; 0 means no
varying part.  Angles ``alc``, ``gic``, ``gtc`` are in degrees, coordinates that
are angles in radians.

The model is plain data: no derived state is cached here, so an editor may
change any field at any time.  Derived structures (index arrays, freedom roles)
are built by the analyses from a model snapshot.
"""
from __future__ import annotations

import copy
import functools
from dataclasses import asdict, dataclass, field, fields
from operator import attrgetter

ANALYSIS_NAMES = {
    0: "kinematic analysis",
    1: "dynamic analysis",
    2: "static analysis",
    3: "static equilibrium position analysis",
}


@dataclass
class Characteristic:
    """The characteristic data (thesis 4.1.1), 12 numbers."""

    nel: int = 0       #: number of elements
    nl: int = 0        #: number of independent closed loops
    nco: int = 0       #: number of varying coordinates (M)
    nj: int = 0        #: number of joints
    dt: float = 0.0    #: time increment
    tt: float = 0.0    #: total time of the analysis
    kd: int = 0        #: analysis: 0 kinematic, 1 dynamic, 2 static, 3 static equilibrium
    ntf: int = 0       #: number of elastic freedoms (Np) - informative, see thesis-notes
    gr: float = 0.0    #: local acceleration of gravity (acts in -y)
    el: float = 0.0    #: modulus of elasticity E
    nvm: int = 0       #: number of variable masses
    npc: int = 0       #: number of primary coordinates

    FIELDS = ("nel", "nl", "nco", "nj", "dt", "tt", "kd", "ntf", "gr", "el", "nvm", "npc")
    INTEGER_FIELDS = ("nel", "nl", "nco", "nj", "kd", "ntf", "nvm", "npc")


@dataclass
class Element:
    """One line element (thesis 4.1.2), 19 numbers."""

    ne: int = 0                #: element number
    cl: float = 0.0            #: constant component of length
    ivl: int = 0               #: signed coordinate number of the varying length
    alc: float = 0.0           #: constant component of orientation, degrees
    ialv: int = 0              #: signed coordinate number of the varying orientation
    nii: int = 0               #: initial joint
    nti: int = 0               #: terminal joint
    N: tuple = (0, 0, 0, 0, 0, 0)  #: global freedom numbers N1..N6 (rot, x', y' at each end)
    gic: float = 0.0           #: constant orientation of the initial end's freedom axes, deg
    igiv: int = 0              #: signed coordinate number of its varying part
    gtc: float = 0.0           #: constant orientation of the terminal end's freedom axes, deg
    igtv: int = 0              #: signed coordinate number of its varying part
    ar: float = 0.0            #: cross-section area A
    ami: float = 0.0           #: area moment of inertia I

    FIELDS = ("ne", "cl", "ivl", "alc", "ialv", "nii", "nti", "N1", "N2", "N3", "N4", "N5",
              "N6", "gic", "igiv", "gtc", "igtv", "ar", "ami")
    INTEGER_FIELDS = ("ne", "ivl", "ialv", "nii", "nti", "N1", "N2", "N3", "N4", "N5", "N6",
                      "igiv", "igtv")

    @property
    def is_virtual(self) -> bool:
        """A virtual element (area and inertia 0) has no part in the structure."""
        return self.ar == 0 and self.ami == 0

    def values(self) -> list:
        """The 19 numbers in deck order."""
        return [self.ne, self.cl, self.ivl, self.alc, self.ialv, self.nii, self.nti,
                *self.N, self.gic, self.igiv, self.gtc, self.igtv, self.ar, self.ami]

    @classmethod
    def from_values(cls, v) -> "Element":
        return cls(ne=v[0], cl=v[1], ivl=v[2], alc=v[3], ialv=v[4], nii=v[5], nti=v[6],
                   N=tuple(v[7:13]), gic=v[13], igiv=v[14], gtc=v[15], igtv=v[16],
                   ar=v[17], ami=v[18])


@dataclass
class Loop:
    """A closed loop (thesis 4.1.3): ``ln`` and the signed elements traced clockwise."""

    ln: int = 0                                   #: loop number
    elements: list = field(default_factory=list)  #: lpe(ln, j); negative = against direction

    @property
    def nle(self) -> int:
        """number of elements in the loop"""
        return len(self.elements)


@dataclass
class Joint:
    """A joint (thesis 4.1.4): lumped inertia and the element path from the origin."""

    jn: int = 0                                # joint number
    xma: float = 0.0                           # lumped mass
    xmoi: float = 0.0                          # lumped mass moment of inertia
    path: list = field(default_factory=list)   # mpe(jn, i): signed elements origin -> joint

    @property
    def npe(self) -> int:
        """number of elements in the path"""
        return len(self.path)


@dataclass
class VariableMass:
    """A variable mass (thesis 4.1.5, chapter II step 8)."""

    mnv: int = 0       #: joint at which the variable mass is lumped
    im1: int = 0       #: element on one side
    im2: int = 0       #: element on the other side
    den: float = 0.0   #: linear density of the moving path


@dataclass
class PrimaryCoordinate:
    """A primary coordinate (thesis 4.1.6)."""

    k: int = 0                                    #: coordinate number
    ti: float = 0.0                               #: initial position
    tiv: float = 0.0                              #: initial velocity
    npf: int = 0                                  #: global freedom of the driving load
    elements: list = field(default_factory=list)  #: nedec: elements joined at that freedom

    @property
    def nedc(self) -> int:
        """number of elements associated with the primary coordinate"""
        return len(self.elements)


SECTION_NAMES = ("uscons", "usload", "drive")


@dataclass
class CodeSections:
    """The three code sections in the DAMES expression language (thesis 4.2)."""

    uscons: str = ""   #: constraints: ntc nsc tc ptc pttc dptc dpttc sc psc dpsc
    usload: str = ""   #: external loads usl(i)
    drive: str = ""    #: known driving loads fpc(i)

    def get(self, name: str) -> str:
        return getattr(self, name.lstrip("#"))


@dataclass
class Settings:
    """Project settings that are not thesis data (kept in the project file)."""

    units: str = "SI"               #: 'SI' or 'IPS' (labels only; values are not converted)
    derive: bool = True             #: derive missing ptc/pttc/dptc/dpttc/psc/dpsc with sympy
    check_derivatives: bool = True  #: compare hand-written derivatives with derived ones
    tolerance: float = 1e-10        #: Newton tolerance on the correction (and residual)
    max_iterations: int = 50        #: Newton iteration limit per step
    integrator: str = "adaptive"    #: forward dynamics: 'adaptive', 'rk4', 'thesis'
    method: str = "DOP853"          #: solve_ivp method for 'adaptive'
    rtol: float = 1e-10
    atol: float = 1e-10
    formulation: str = "reduced"    #: forward dynamics: 'reduced' or 'thesis'
    #: equilibrium (kd = 3): 'exact' Jacobian of D, or 'thesis' (sixth-order differences)
    equilibrium_derivatives: str = "exact"
    equilibrium_line_search: bool = True   #: backtrack on |D| so sketched guesses converge
    #: keep every N-th output step (and the last) in the results: long runs in little memory
    output_every: int = 1
    gui: dict = field(default_factory=dict)  #: window layout, chosen curves ...


@functools.lru_cache(maxsize=8)
def run_option_fields(cls) -> tuple:
    """The run options a settings class holds, its fields but the GUI layout, and a
    getter of their values as a tuple (read once: dataclasses.fields costs more than
    the rest of api.options_for)."""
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
    comments: str = ""          # free text / the deck's header comments (kept on round trip)
    #: where each record field stood in the deck it was read from, (record, number,
    #: field) -> (line, column), 1-based (field None: the record's first number); the
    #: names are those of :class:`~dames_core.errors.Problem`.  Not saved.
    locations: dict = field(default_factory=dict, compare=False, repr=False)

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
        return d
