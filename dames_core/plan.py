"""Topology plans: what validate() and a run derive from a small model's topology alone,
kept for the next model of the same topology (docs/design.md, "Topology plans").

A design sweep, an editor's live check and a re-run change values (lengths, angles,
masses, areas, the start, dt, gravity) and keep the topology: which elements meet at
which joints, the loops, the paths, the coordinate and freedom numbers, the primary
records, the code and the settings.  Everything built from the topology alone (index
arrays, the freedom roles, labels, and the verdict "the topology checks find nothing")
is then the same, and is built once.

The key holds every field such a part reads, and nothing is cached that reads
another: a part of the plan is built by the same code as without a plan, from the
model at hand, the first time a model of that topology asks for it.  The key also
holds which elements are virtual (ar = ami = 0) and gic, gtc (the supports' axes
group the reactions); a model with a negative ar, ami, xma, xmoi or den has no plan
(the topology checks report those).

Only models below ``NUMPY_FROM`` elements and joints have plans (their fixed cost is
what a plan saves; a large model's key would cost more).  A plan is registered for
later models only when validate()'s characteristic and topology checks found no error
(the topology checks' warnings are kept with it and given again); the parts are
read-only arrays and immutable values, so threads share them (two building one part at
once build the same thing; the last one stays).
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from itertools import chain
from operator import attrgetter, not_

import numpy as np
import scipy.sparse as sp

from .model import Characteristic, run_option_fields

MAX_PLANS = 32        # topologies kept (the most recently used)
_NUMPY_FROM = 64      # geometry.NUMPY_FROM (not imported: geometry imports this module)

_plans: OrderedDict = OrderedDict()
_lock = threading.Lock()

_ELEMENT = attrgetter("ne", "ivl", "ialv", "nii", "nti", "igiv", "igtv", "N", "gic", "gtc",
                      "ar", "ami")
_JOINT = attrgetter("jn", "path", "xma", "xmoi")
_VM = attrgetter("mnv", "im1", "im2", "den")
_PRIMARY = attrgetter("k", "npf", "elements")
_LOOP = attrgetter("ln", "elements")
_CHAR_INTS = attrgetter(*Characteristic.INTEGER_FIELDS)
_CODE = attrgetter("uscons", "usload", "drive")


def topology_key(model):
    """The hashable topology of ``model`` (module docstring); None when it has no plan:
    a large model; a negative ar, ami, xma, xmoi or den, or ar = 0 without ami = 0
    (validate's messages show their values); a value that cannot be hashed.

    Numbers compare by value (2.0 and numpy's 2 are 2): the parts read them with int()
    and float(), as the checks do (the labels too)."""
    els, joints = model.elements, model.joints
    if len(els) >= _NUMPY_FROM or len(joints) >= _NUMPY_FROM:
        return None
    try:
        # field by field (zip of the records' tuples): C loops, no Python per record
        e = tuple(zip(*map(_ELEMENT, els))) or ((),) * 12
        j = tuple(zip(*map(_JOINT, joints))) or ((),) * 4
        v = tuple(zip(*map(_VM, model.variable_masses))) or ((),) * 4
        p = tuple(zip(*map(_PRIMARY, model.primaries))) or ((),) * 3
        lp = tuple(zip(*map(_LOOP, model.loops))) or ((),) * 2
        slots, paths = tuple(map(tuple, e[7])), tuple(map(tuple, j[1]))
        listed, loops = tuple(map(tuple, p[2])), tuple(map(tuple, lp[1]))
        char = _CHAR_INTS(model.char)
        if min(chain(e[10], e[11], j[2], j[3], v[3]), default=0) < 0:
            return None
        virtual = tuple(map(not_, e[10]))
        if virtual != tuple(map(not_, e[11])):
            return None
        key = (char, e[:7], slots, e[8], e[9], virtual, j[0], paths, v[:3], p[0], p[1],
               listed, lp[0], loops, len(model.estimates), _CODE(model.code),
               _settings(model.settings))
        hash(key)
    except TypeError:   # a list where a number belongs, an unhashable setting ...
        return None
    return key


def _settings(settings):
    return run_option_fields(type(settings))[1](settings)   # every setting but the layout


def registered(key) -> dict | None:
    """The plan of a topology that validate() found clean, or None."""
    if key is None:
        return None
    plan = _plans.get(key)   # (each OrderedDict call is atomic: no lock needed to read)
    if plan is not None:
        try:
            _plans.move_to_end(key)
        except KeyError:      # evicted by another thread meanwhile: still a good plan
            pass
    return plan


def register(key, plan: dict) -> None:
    """Keep ``plan`` for the later models of topology ``key`` (validate() found none of
    its problems)."""
    with _lock:
        _plans[key] = plan
        _plans.move_to_end(key)
        while len(_plans) > MAX_PLANS:
            _plans.popitem(last=False)


def clear() -> None:
    """Forget every plan (tests compare runs with and without one)."""
    with _lock:
        _plans.clear()


def part(plan: dict | None, name: str, build, read_only: bool = True):
    """``plan[name]``, built by ``build()`` when the plan has none yet (without a plan,
    built every time).  Its numpy arrays (also inside tuples) are made read-only: every
    run of the topology shares them, and none may change them (``read_only=False``: the
    inputs of compiled kernels, which numba would compile anew for read-only arrays;
    the kernels only read them)."""
    if plan is None:
        return build()
    value = plan.get(name, _NONE)
    if value is _NONE:
        value = build()
        plan[name] = _read_only(value) if read_only else value
    return value


def _read_only(value):
    if isinstance(value, np.ndarray):
        value.setflags(write=False)
    elif isinstance(value, tuple):
        for x in value:
            _read_only(x)
    elif sp.issparse(value):   # (a model of few elements but very many coordinates)
        for a in (getattr(value, name, None) for name in ("data", "indices", "indptr")):
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
    return value


_NONE = object()
