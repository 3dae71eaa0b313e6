"""Assemblies for tests that build an analysis's pieces themselves.

``assembly_of(model)`` is the Assembly a run starts from (the model must have no
error).  ``unchecked(model)`` assembles a model the checks reject, from the parts the
checks built: the analyses keep their own guards (counts, singular positions) for
what changes during a run, and these tests reach them directly."""
from __future__ import annotations

from dames_core.api import options_for
from dames_core.analyses.common import Setup
from dames_core.assembly import Assembly, Topology, prepare, snapshot
from dames_core.validate import check


def assembly_of(model) -> Assembly:
    problems, assembly = prepare(model)
    assert assembly is not None, [str(p) for p in problems if p.severity == "error"]
    return assembly


def unchecked(model) -> Assembly:
    model = snapshot(model)
    found = check(model)
    topology = Topology(model, found.roles, found.grouped, (), found.sections,
                        found.geometry.index)
    return Assembly(model, topology, found.geometry, found.counts, ())


def setup_for(model, kind, checked=True, **options) -> Setup:
    """The Setup of a run of ``kind`` on ``model`` with ``options``."""
    assembly = assembly_of(model) if checked else unchecked(model)
    return Setup(assembly, options_for(assembly.model, options), kind=kind)
