"""No tests here: the models that several test modules build (tests/test_*.py never import
one another; tests/test_architecture.py keeps it so).

- pendulum chains: rigid (the fast forward paths) and with element freedoms (the
  equations of motion, the structure of a chain);
- the telescoping two-arm mechanism of the fast paths;
- the straight steel beam of the structure tests, and its reference section;
- shipped examples with one change that makes a run fail at a known time;
- the small models of validate() and the plans, and copies of them with slips (and of
  a grid frame);
- the user code of a thesis deck, split by hand.
"""
from __future__ import annotations

import copy
import functools

import numpy as np

from assemblies import assembly_of
from bench import chain as bench_chain
from conftest import EXAMPLES, THESIS_DECKS, thesis_deck
from dames_core import api
from dames_core.analyses.common import Setup
from dames_core.analyses.forward import Forward
from dames_core.model import (Characteristic, CodeSections, Element, Joint, Model,
                              PrimaryCoordinate)


# -- mechanisms for forward dynamics ------------------------------------------------------

def forward_model(elements, joints, primaries, drive="return\n", usload="return\n", M=None):
    """A forward-dynamics model (kd = 1, 0.2 s in steps of 0.1 s, g = 9.81) of the given
    elements, joints and primaries: no loads other than ``usload``, no loops or user
    constraints, the primaries driven by ``drive``; M coordinates (default: the primaries)."""
    n = len(primaries)
    char = Characteristic(nel=len(elements), nl=0, nco=M or n, nj=len(joints), dt=0.1,
                          tt=0.2, kd=1, gr=9.81, el=1.0, npc=n)
    code = CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload=usload, drive=drive)
    return Model(char=char, elements=elements, joints=joints, primaries=primaries, code=code)


def telescope(drive):
    """Arm 1 turns with phi1 and slides out with phi2, arm 2 turns with phi3; masses
    and moments of inertia at both ends; primaries listed out of order (3, 1, 2)."""
    els = [Element(ne=1, cl=0.8, ivl=2, ialv=1, nii=1, nti=2),
           Element(ne=2, cl=0.6, alc=30.0, ialv=-3, nii=2, nti=3)]
    joints = [Joint(jn=1), Joint(jn=2, xma=1.5, xmoi=0.2, path=[1]),
              Joint(jn=3, xma=0.7, xmoi=0.05, path=[1, 2])]
    prim = [PrimaryCoordinate(k=k, ti=v, elements=[1]) for k, v in ((3, 0.4), (1, -0.3),
                                                                       (2, 0.1))]
    return forward_model(els, joints, prim, drive=drive)


def rigid_chain(n, drive=None):
    """An n-link pendulum chain of rigid unit links hanging from joint 1: link i turns
    with phi_i (a primary, starting at -1.2 rad), a point mass 1 + 0.1 i at its far end;
    the primaries' forces from ``drive`` (default: none, the chain swings freely)."""
    els = [Element(ne=i, cl=1.0, ialv=i, nii=i, nti=i + 1) for i in range(1, n + 1)]
    joints = [Joint(jn=1)] + [Joint(jn=i + 1, xma=1.0 + 0.1 * i, path=list(range(1, i + 1)))
                              for i in range(1, n + 1)]
    prim = [PrimaryCoordinate(k=i, ti=-1.2, elements=[i]) for i in range(1, n + 1)]
    drive = drive or "\n".join(f"fpc({i})=0" for i in range(1, n + 1)) + "\nreturn\n"
    return forward_model(els, joints, prim, drive=drive)


def elastic_chain(n, masses):
    """An n-link pendulum chain: element k turns with phi_k, point masses at the link ends.

    The elements carry freedoms and a section (area 1, second moment 1), so the chain is
    also a structure: element k's far end has freedoms 3k-2 .. 3k (rotation, x', y'), its
    near end shares joint k's x', y' and turns with 3n+k, primary k's freedom (hinged
    joints); joint 1 is held (restrained number 4n+1)."""
    fixed = 4 * n + 1          # the restrained number; primaries 3n+1 .. 4n
    els = [Element(ne=k, cl=1.0 + 0.1 * k, ialv=k, nii=k, nti=k + 1,
                   N=(3 * n + k, 3 * k - 4 if k > 1 else fixed, 3 * k - 3 if k > 1 else fixed,
                      3 * k - 2, 3 * k - 1, 3 * k), ar=1.0, ami=1.0)
           for k in range(1, n + 1)]
    joints = [Joint(jn=1)] + [Joint(jn=k + 1, xma=masses[k - 1], path=list(range(1, k + 1)))
                              for k in range(1, n + 1)]
    prim = [PrimaryCoordinate(k=k, ti=-1.2, npf=3 * n + k, elements=[k]) for k in range(1, n + 1)]
    return Model(char=Characteristic(nel=n, nco=n, nj=n + 1, dt=0.01, tt=0.1, kd=1, gr=9.81,
                                     el=1.0, npc=n), elements=els, joints=joints, primaries=prim)


def forward(model):
    """The forward-dynamics analysis of ``model`` with its default options (its rhs, its
    partitioned state, its equations of motion)."""
    return Forward(Setup(assembly_of(model), api.options_for(model, {}), kind="forward"))


# -- structures ---------------------------------------------------------------------------

#: the reference beam: steel (E = 2e11 Pa), area 1e-3 m^2, second moment 1e-6 m^4, 2 m long
E, A, I, L = 2e11, 1e-3, 1e-6, 2.0


def beam_model(n=1, L=2.0, E=2e11, A=1e-3, I=1e-6, alc=0.0, gamma=0.0, base="clamped",
               tip=None):
    """A straight beam of n elements from joint 1 (at the origin) to joint n+1.

    Joint j >= 2 has freedoms 3(j-2)+1..+3 (rotation, x', y'); the restrained number
    is 3n+1.  ``base`` 'clamped' holds all of joint 1, 'pinned' leaves its rotation
    free (freedom 3n+1 then, restrained 3n+2).  ``tip`` 'roller' holds the tip's y'.
    """
    R = 3 * n + (2 if base == "pinned" else 1)
    base_N = (3 * n + 1, R, R) if base == "pinned" else (R, R, R)
    els = []
    for e in range(1, n + 1):
        ni = base_N if e == 1 else (3 * e - 5, 3 * e - 4, 3 * e - 3)
        nt = (3 * e - 2, 3 * e - 1, 3 * e)
        if e == n and tip == "roller":
            nt = (nt[0], nt[1], R)
        els.append(Element(ne=e, cl=L / n, alc=alc, nii=e, nti=e + 1, N=ni + nt,
                           gic=gamma, gtc=gamma, ar=A, ami=I))
    joints = [Joint(jn=j, path=list(range(1, j))) for j in range(1, n + 2)]
    return Model(char=Characteristic(nel=n, nj=n + 1, el=E), elements=els, joints=joints)


# -- runs that fail at a known time (a shipped example with one change) --------------------

FOURBAR_TC = "tc(1)=2*pi*tm+0.5-ti(1)"


def fourbar_with(term: str, **settings):
    """The example four-bar with ``term`` added to its crank's constraint tc(1) (a term
    that is zero where it is defined), and the given run settings."""
    m = api.load(EXAMPLES / "fourbar.dames")
    m.code.uscons = m.code.uscons.replace(FOURBAR_TC, FOURBAR_TC + term)
    for k, v in settings.items():
        setattr(m.settings, k, v)
    return m


def slider_driven_to(x_end: float, tt: float = 1.0):
    """The slider-crank with the slider driven from x = 0.39 to x_end at t = tt."""
    m = api.load(EXAMPLES / "slider-crank.dames")
    m.char.tt = tt
    m.code.uscons = f"ntc=1\nnsc=0\ntc(1)=0.39+({x_end}-0.39)*tm/{tt}-ti(3)\nreturn\n"
    return m


def pendulum_driven_by(drive: str):
    """Example 1a's free pendulum with the force fpc(1) = ``drive`` on its primary."""
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    m.code.drive = f"fpc(1)={drive}\nreturn\n"
    return m


def robot_loaded_by(usload: str):
    """Example 5's 3R robot with ``usload`` as its #usload section."""
    m = api.load(EXAMPLES / "ex5-3r-robot.dames")
    m.code.usload = usload
    return m


def cam_follower_shrinking():
    """Example 4 with element 2's length 0.108 - 0.5 t - (rise): zero just after t = 0.2."""
    m = api.load(EXAMPLES / "ex4-disk-cam.dames")
    m.code.uscons = m.code.uscons.replace("tc(2)=.140-ti(1)-ti(2)",
                                          "tc(2)=.140-ti(1)-ti(2)-0.5*tm") \
                                 .replace("pttc(2)=0", "pttc(2)=-0.5")
    return m


#: the slider-crank's outer dead centre (crank 0.1 and rod 0.3 in line, offset 0.02): the
#: slider's largest x
DEAD_CENTRE = float(np.sqrt(0.4**2 - 0.02**2))


# -- small models and copies of them with slips ---------------------------------------------

@functools.lru_cache(maxsize=None)
def small_models() -> list:
    """Every thesis deck, every .dames example and bench chains of 1, 3 and 8 links, as
    loaded (one list, built once: the modules that use it share its models)."""
    paths = sorted(THESIS_DECKS.glob("*.dat")) + sorted(EXAMPLES.glob("*.dames"))
    return [api.load(p) for p in paths] + [bench_chain.chain_model(n) for n in (1, 3, 8)]


SLIPS = {   # field -> values a slip may give it
    "element": {"ne": [0, 1, 2.0, 1000], "nii": [0, 1, 2, 2.0, 2.5, 50, True],
                "nti": [0, 1, 3, 3.0, 50], "ivl": [0, -1, 2, 50, 2.0, 1.5],
                "ialv": [0, 1, -50, np.int64(2)], "igiv": [0, 50], "igtv": [-50, 0],
                "ar": [0.0, -1.0, 1.0, 0, 2, np.float64(1.0)], "ami": [0.0, -1.0, 1.0, 3],
                "cl": [float("nan"), 1, True, 0.0], "gic": [float("inf"), 30.0]},
    "joint": {"jn": [0, 1, 2.0, 99], "xma": [-1.0, float("nan"), 1, False], "xmoi": [-1.0]},
    "primary": {"k": [0, 1, 2, 99], "npf": [0, -1, 1, 2], "ti": [float("nan"), 1]},
    "char": {"nel": [0, 2.0, True], "nco": [-1, 0, 1], "kd": [0, 1, 2, 3, 5],
             "dt": [float("nan"), 0.0], "gr": [1, np.float64(9.81)], "npc": [0, 1]},
}


def frame_slips() -> list:
    """A 364-element grid frame (bench/frames.py) and copies of it with one slip each:
    the element, joint and path checks of a model too large to read value by value."""
    import random as _random

    from bench import frames
    base = frames.frame_model(*frames.frame_size(600))   # 13 x 14 bays, 364 elements
    E = lambda m, i: m.elements[i]   # noqa: E731
    slips = [
        lambda m: setattr(E(m, 3), "nii", 99999),
        lambda m: setattr(E(m, 5), "nti", E(m, 5).nii),
        lambda m: setattr(E(m, 7), "ivl", 5),
        lambda m: setattr(E(m, 9), "ar", -1.0),
        lambda m: setattr(E(m, 11), "ami", 0.0),
        lambda m: setattr(E(m, 13), "N", (1, 2, 3, -4, 5, 6)),
        lambda m: setattr(E(m, 15), "N", (0, 2, 3, 4, 5, 6)),
        lambda m: setattr(E(m, 17), "cl", float("nan")),
        lambda m: setattr(E(m, 61), "gic", 30.0),          # shared translation off axis
        lambda m: setattr(E(m, 61), "gic", 0.5),           # ... by less than 1 deg
        lambda m: setattr(E(m, 21), "N", E(m, 40).N),      # freedoms at two joints
        lambda m: setattr(E(m, 63), "N", (E(m, 63).N[1],) + E(m, 63).N[1:]),  # rot = x
        lambda m: setattr(E(m, 25), "ne", 3),              # a repeated element number
        lambda m: setattr(E(m, 27), "nii", 2.0),           # a float that is a whole number
        lambda m: setattr(E(m, 29), "cl", 3.5),            # (a valid slip)
        lambda m: setattr(E(m, 31), "N", (1, 2, 3, 4, 5, np.int64(6))),
        lambda m: setattr(m.joints[4], "xma", float("inf")),
        lambda m: setattr(m.joints[4], "xma", -1.0),
        lambda m: setattr(m.joints[5], "jn", 5),
        lambda m: setattr(m.joints[6], "path", [1, 2]),
        lambda m: setattr(m.joints[6], "path", []),
    ]
    out = [base]
    for slip in slips:
        m = copy.deepcopy(base)
        slip(m)
        out.append(m)
    rng = _random.Random(5)
    return out + [broken(base, rng) for _ in range(30)]


def slip_cases() -> list:
    """The small models, copies of them with slips (:func:`broken`) and
    :func:`frame_slips`, in a fixed order (tests/validate_golden.json holds their
    problems)."""
    import random as _random
    rng = _random.Random(13)
    models = small_models()
    return list(models) + [broken(rng.choice(models), rng) for _ in range(300)] + \
        frame_slips()


def problem_rows(problems) -> list:
    """Problems as JSON rows: record, number, field, message, severity, line, column."""
    return [[p.record, p.number, p.field, p.message, p.severity, p.line, p.column]
            for p in problems]


def broken(model, rng):
    """A copy with one to three slips: numbers, ends, freedoms, reals and lists."""
    m = copy.deepcopy(model)
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(["element", "element", "N", "joint", "path", "loop", "primary",
                           "char"])
        if kind == "N" and m.elements:
            e = rng.choice(m.elements)
            N = list(e.N)
            N[rng.randrange(len(N))] = rng.choice([0, -1, 0.5, 2.0, np.int64(3), max(N) + 1])
            e.N = tuple(N) if rng.random() < 0.8 else tuple(N[:5])
        elif kind in ("path", "loop"):
            lists = [j.path for j in m.joints] if kind == "path" else \
                [lp.elements for lp in m.loops]
            lists = [x for x in lists if x]
            if lists:
                x = rng.choice(lists)
                i = rng.randrange(len(x))
                x[i] = rng.choice([0, -x[i], x[i] + 1, 99, float(x[i]), True, 2.5])
        else:
            records = {"element": m.elements, "joint": m.joints, "primary": m.primaries,
                       "char": [m.char]}[kind]
            if records:
                name, values = rng.choice(list(SLIPS[kind].items()))
                setattr(rng.choice(records), name, rng.choice(values))
    return m


# -- the thesis decks' user code ------------------------------------------------------------

HEADERS = ("#uscons", "#usload", "#drive")


def deck_sections(stem) -> dict:
    """The code part of a deck, split by hand (independent of the deck reader)."""
    lines = thesis_deck(stem).read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["#uscons"])
    out, name = {}, None
    for ln in lines[start:]:
        word = (ln.split() or [""])[0].lower()
        if word in HEADERS:
            name, out[word[1:]] = word[1:], []
        elif word == "#end":
            name = None
        elif name:
            out[name].append(ln)
    return {k: "\n".join(v) for k, v in out.items()}
