"""A large model in the desktop program (issue 23): a grid frame of 10^4 freedoms (bench
case 5's generator) opens in the main window, runs its static analysis, and shows every
presentation of the results window offscreen; every freedom, element and joint is named
(the names right, from the generator's own numbering, and unique), the lists hold one
row a curve, the drawings hold one item per kind.  The timings are bench case 7's.

Also: the freedom names, built at once (``FreedomRoles.places``), are those the roles
give freedom by freedom, for every shipped example."""
from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt

from bench import frames
from dames_core import api, prepare
from dames_gui.app import run_to_end
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401
from dames_gui.views import result_series as rs
from dames_gui.views.mechanism_view import LABEL_LIMIT

from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]

FREEDOMS = 10_000
KIND = {"rotation": "rotation", "x": "x'", "y": "y'"}


def _name_one_by_one(roles, n):
    """A freedom's name from ``kinds_of`` and ``joints_of`` (the definition)."""
    joints = roles.joints_of(n)
    where = f" at joint {', '.join(map(str, joints))}" if joints else ""
    return f"X{n} ({'/'.join(KIND[k] for k in roles.kinds_of(n))}{where})"


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.dames")), ids=lambda p: p.stem)
def test_freedom_names_at_once_are_those_of_each_freedom(path):
    _problems, assembly = prepare(api.load(path))
    roles = assembly.roles
    numbers = roles.numbers() + [roles.numbers()[0], 10**6]   # a repeat, an unused one
    assert rs.freedom_names(roles, numbers) == [_name_one_by_one(roles, n) for n in numbers]


def _frame_names(nx, ny):
    """The generator's numbering (bench/frames.py): joint (i, j) is 1 + j (nx + 1) + i;
    above the base its rotation, x, y are 3 ((j - 1)(nx + 1) + i) + 1, 2, 3."""
    cols, out = nx + 1, {}
    for j in range(1, ny + 1):
        for i in range(cols):
            k, jn = 3 * ((j - 1) * cols + i), 1 + j * cols + i
            out[k + 1] = f"X{k + 1} (rotation at joint {jn})"
            out[k + 2] = f"X{k + 2} (x' at joint {jn})"
            out[k + 3] = f"X{k + 3} (y' at joint {jn})"
    return out


def test_a_frame_of_ten_thousand_freedoms_opens_runs_and_shows_everything(main_window):
    nx, ny = frames.frame_size(FREEDOMS)
    model = frames.frame_model(nx, ny)
    w = main_window
    # opened as a file is (the document's model replaced, checked, drawn): the reading of
    # the file is the io tests' (and the bench's) business
    w.doc.set_model(model, None)
    elastic = [e for e in model.elements if not e.is_virtual]
    nj = len(model.joints)
    assert len(model.elements) > LABEL_LIMIT and nj > LABEL_LIMIT
    # the data editor: one row a record; the problems panel: none
    assert w.data_editor.pages["elements"].table_model.rowCount() == len(model.elements)
    assert w.problems.texts() == ["No problems found."]
    # the picture: one item a kind, each with every element's ends; no names (too many)
    pic = w.data_editor.picture
    assert pic.positions.shape == (nj, 2)
    assert len(pic.real.getData()[0]) == 2 * len(elastic)
    assert len(pic.virtual.getData()[0]) == 2 * (len(model.elements) - len(elastic))
    assert pic.labels == [] and pic.element_labels == []
    w.show_page("elements")
    w.data_editor.select_cell("elements", 5000, 0)     # highlighted, from the arrays
    e = model.elements[5000]
    rows = {j.jn: i for i, j in enumerate(model.joints)}
    x, y = pic.hilite.getData()
    assert np.allclose(np.c_[x, y], pic.positions[[rows[e.nii], rows[e.nti]]])

    run_to_end(w)
    assert w.last_run_error is None
    results = w.doc.results
    assert results.kind == "static" and results.n == 1
    r = w.show_results()
    r.resize(1100, 750)
    keys = r.presentation_keys()
    assert {"forces", "deflections", "joints", "paths", "extras"} <= set(keys)
    expected_counts = {"forces": len(elastic), "deflections": results.X.shape[1],
                       "joints": 2 * nj, "paths": nj}
    for key in keys:
        r.set_presentation(key)
        names = rs.choices(results, model, key, w.doc.current_assembly())
        assert r.curve_model.rowCount() == len(names)
        assert r.curve_model.names == names
        assert len(set(names)) == len(names), key       # unique
        if key in expected_counts:
            assert len(names) == expected_counts[key], key
        if key not in ("tables", "structure"):    # pages of their own, without curves
            assert len(r.plot.curves) == len(r.chosen[key]) <= 4   # a few, not all
        assert not r.grab().isNull()
    # the freedom names: the generator's own (every active freedom: 3 a joint above the
    # base, restrained one apart)
    r.set_presentation("deflections")
    truth = _frame_names(nx, ny)
    freedoms = [int(n) for n in results.extra_labels["X"]]
    assert sorted(freedoms) == sorted(truth)
    assert r.curve_model.names == [truth[n] for n in freedoms]
    # ticking one deep in the list shows it, and its numbers are the run's
    row = len(freedoms) - 7
    r.curve_model.setData(r.curve_model.index(row), Qt.Checked, Qt.CheckStateRole)
    assert r.chosen["deflections"][-1] == row
    assert r.plot.curves[-1].name() == truth[freedoms[row]]
    np.testing.assert_array_equal(r.plot.curves[-1].yData, results.X[:, row])
    r.set_chosen([])
    assert r.curve_model.checked() == [] and r.plot.curves == []
    # the element names, in element order
    r.set_presentation("forces")
    assert r.curve_model.names == [f"element {e.ne}" for e in elastic]
