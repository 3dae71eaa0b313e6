"""Results files: BK1..BK6 (thesis 4.3), CSV and NPZ from a hand-made Results."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from dames_core.io import read_model
from dames_core.io.results_files import read_npz, write_results
from dames_core.results import ResultsBuilder

RNG = np.random.default_rng(7)


def made(kind="inverse", n=4, M=2, nj=3, Np=3, nel=2, with_X=True, with_loads=True):
    """Rows of known random values (awkward reals, so exactness is tested)."""
    b = ResultsBuilder(kind, n, M, nj, Np, nel, joint_numbers=[1, 2, 5][:nj],
                       element_numbers=list(range(1, nel + 1)))
    rows = []
    for i in range(n):
        row = dict(t=0.005 * i if kind != "equilibrium" else i + 1,
                   q=RNG.normal(size=M), qd=RNG.normal(size=M), qdd=RNG.normal(size=M),
                   joint_pos=RNG.normal(size=(nj, 2)), joint_vel=RNG.normal(size=(nj, 2)),
                   joint_acc=RNG.normal(size=(nj, 2)))
        if with_X:
            row["X"] = RNG.normal(size=Np)
        if with_loads:
            row["element_loads"] = RNG.normal(size=(nel, 6))
        row["energy"] = RNG.normal()
        row["reactions"] = RNG.normal(size=2)
        b.add(**row)
        rows.append(row)
    b.extra_labels["reactions"] = ["Rx_j1", "Ry_j1"]
    b.info["eigenvalues"] = np.array([1.5, -2.0])
    return b, rows


def read_bk(path):
    lines = path.read_text().splitlines()
    comments = [ln for ln in lines if ln.startswith(";")]
    data = np.array([[float(x) for x in ln.split()] for ln in lines if not ln.startswith(";")])
    return comments, data


def read_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if not r[0].startswith("#")]
    return rows[0], np.array(rows[1:], dtype=float)


def test_bk_files_hold_the_thesis_columns(tmp_path):
    b, rows = made()
    written = write_results(b.build(), tmp_path, "ROBOT", formats=("bk",))
    assert [p.name for p in written] == [f"ROBOT.BK{i}" for i in range(1, 7)]
    t = np.array([r["t"] for r in rows])
    for number, key in ((1, "q"), (2, "qd"), (3, "qdd")):
        comments, data = read_bk(tmp_path / f"ROBOT.BK{number}")
        assert comments[-1] == "; t phi1 phi2"
        assert np.array_equal(data, np.column_stack([t, [r[key] for r in rows]]))
    comments, data = read_bk(tmp_path / "ROBOT.BK4")
    assert comments[-1].split()[1:8] == ["t", "x_j1", "y_j1", "x_j2", "y_j2", "x_j5", "y_j5"]
    assert comments[-1].split()[8:10] == ["vx_j1", "vy_j1"]
    assert comments[-1].split()[-1] == "ay_j5"
    r1 = rows[1]
    assert np.array_equal(data[1], np.concatenate([[r1["t"]], r1["joint_pos"].ravel(),
                                                   r1["joint_vel"].ravel(),
                                                   r1["joint_acc"].ravel()]))
    _, data = read_bk(tmp_path / "ROBOT.BK5")
    assert np.array_equal(data[:, 1:], [r["X"] for r in rows])
    comments, data = read_bk(tmp_path / "ROBOT.BK6")
    assert comments[-1].split()[1:4] == ["t", "P1_e1", "P2_e1"]
    assert np.array_equal(data[2, 7:13], rows[2]["element_loads"][1])


def test_csv_and_npz_round_trip_every_value(tmp_path):
    b, rows = made()
    res = b.build()
    write_results(res, tmp_path, "m", formats=("csv", "npz"))
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["m.npz", "m_accelerations.csv", "m_displacements.csv",
                     "m_element_loads.csv", "m_energy.csv", "m_joints.csv", "m_positions.csv",
                     "m_reactions.csv", "m_velocities.csv"]
    header, data = read_csv(tmp_path / "m_velocities.csv")
    assert header == ["t", "phi1", "phi2"] and np.array_equal(data[:, 1:], res.qd)
    header, data = read_csv(tmp_path / "m_joints.csv")
    assert header[:3] == ["t", "x_j1", "y_j1"] and len(header) == 1 + 3 * 3 * 2
    assert np.array_equal(data[:, 7:13], res.joint_vel.reshape(4, 6))
    header, data = read_csv(tmp_path / "m_reactions.csv")
    assert header == ["t", "Rx_j1", "Ry_j1"]
    assert np.array_equal(data[:, 1:], [r["reactions"] for r in rows])
    assert read_csv(tmp_path / "m_energy.csv")[0] == ["t", "energy"]
    back = read_npz(tmp_path / "m.npz")
    for name in ("t", "q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc", "X",
                 "element_loads"):
        assert np.array_equal(getattr(back, name), getattr(res, name)), name
    assert set(back.extras) == {"energy", "reactions"}
    assert np.array_equal(back.extras["reactions"], res.extras["reactions"])
    assert (back.kind, back.joint_numbers, back.extra_labels) == \
           ("inverse", [1, 2, 5], {"reactions": ["Rx_j1", "Ry_j1"]})
    assert back.info == {"eigenvalues": [1.5, -2.0]}


def test_not_computed_quantities_are_left_out(tmp_path):
    b, _ = made(kind="kinematic", with_X=False, with_loads=False)
    names = [p.name for p in write_results(b.build(), tmp_path, "k", formats=("bk", "csv"))]
    assert "k.BK5" not in names and "k.BK6" not in names
    assert "k_displacements.csv" not in names and "k_positions.csv" in names
    back = read_npz(write_results(b.build(), tmp_path, "k", formats=("npz",))[0])
    assert back.X.shape == (4, 3) and np.isnan(back.X).all()    # the NPZ keeps them


def test_equilibrium_writes_only_bk1_and_joint_positions(tmp_path):
    b, rows = made(kind="equilibrium")
    names = [p.name for p in write_results(b.build(), tmp_path, "ex7", formats=("bk",))]
    assert names == ["ex7.BK1", "ex7.BK4"]
    comments, data = read_bk(tmp_path / "ex7.BK4")
    assert comments[-1].split()[1:] == ["iteration", "x_j1", "y_j1", "x_j2", "y_j2", "x_j5",
                                        "y_j5"]
    assert data[:, 0].tolist() == [1, 2, 3, 4]
    assert read_csv(write_results(b.build(), tmp_path, "ex7", formats=("csv",))[0])[0][0] == \
        "iteration"


def test_static_bk6_is_a_table_of_elastic_elements(tmp_path, deck):
    model = read_model(deck("ex6"))         # elements 1 and 5 are virtual
    virtual = [e.ne for e in model.elements if e.is_virtual]
    assert virtual, "ex6 has virtual elements"
    b, rows = made(kind="static", n=1, nel=5)
    write_results(b.build(), tmp_path, "s", formats=("bk",), model=model)
    lines = (tmp_path / "s.BK6").read_text().splitlines()
    assert "; element P1 P2 P3 P4 P5 P6" in lines
    table = [ln.split() for ln in lines if not ln.startswith(";")]
    elastic = [e.ne for e in model.elements if not e.is_virtual]
    assert [int(r[0]) for r in table] == elastic
    for r in table:
        assert [float(x) for x in r[1:]] == rows[0]["element_loads"][int(r[0]) - 1].tolist()


def test_partial_results_say_so_first(tmp_path):
    b, _ = made()
    res = b.build(partial=True, message="no convergence at t = 0.015")
    for p in write_results(res, tmp_path, "f", formats=("bk", "csv")):
        first = p.read_text().splitlines()[0]
        assert first[0] in ";#" and "PARTIAL results: no convergence at t = 0.015" in first
    back = read_npz(write_results(res, tmp_path, "f", formats=("npz",))[0])
    assert back.partial and back.message == "no convergence at t = 0.015"


def test_unknown_format_is_a_usage_error(tmp_path):
    from dames_core.errors import UsageError
    with pytest.raises(UsageError, match="xlsx"):
        write_results(made()[0].build(), tmp_path, "x", formats=("xlsx",))


def _with_driving_loads():
    b = ResultsBuilder("inverse", 3, 1, 1, 0, 1, joint_numbers=[1], element_numbers=[1])
    for i in range(3):
        b.add(0.1 * i, q=[0.2 * i], driving_loads=[1.5 + i], reactions=[0.25 * i, -1.0])
    b.extra_labels["driving_loads"] = ["T at joint 1 (rotation 4, element 1)"]
    return b.build()


def test_driving_loads_have_one_name_in_every_file(tmp_path):
    """extras["driving_loads"], the NPZ array driving_loads, FNAME_driving_loads.csv."""
    res = _with_driving_loads()
    write_results(res, tmp_path, "r", formats=("csv", "npz"))
    header, data = read_csv(tmp_path / "r_driving_loads.csv")
    assert header == ["t", "T at joint 1 (rotation 4, element 1)"]
    assert data[:, 1].tolist() == [1.5, 2.5, 3.5]
    with np.load(tmp_path / "r.npz") as z:
        assert "driving_loads" in z.files and not any(k.startswith("extra_") for k in z.files)
        assert z["driving_loads"][:, 0].tolist() == [1.5, 2.5, 3.5]
    back = read_npz(tmp_path / "r.npz")
    assert set(back.extras) == {"driving_loads", "reactions"}
    assert back.extras["driving_loads"][:, 0].tolist() == [1.5, 2.5, 3.5]


def test_an_older_npz_with_extra_prefixes_still_reads(tmp_path):
    """Files written before issue 20 named the extras extra_<name>."""
    import json
    res = _with_driving_loads()
    arrays = {k: getattr(res, k) for k in ("t", "q", "qd", "qdd", "joint_pos", "joint_vel",
                                           "joint_acc", "X", "element_loads")}
    arrays.update({f"extra_{k}": v for k, v in res.extras.items()})
    meta = {"kind": "inverse", "partial": False, "message": "", "joint_numbers": [1],
            "element_numbers": [1], "extra_labels": res.extra_labels, "warnings": [],
            "info": {}}
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "old.npz", **arrays)
    back = read_npz(tmp_path / "old.npz")
    assert set(back.extras) == {"driving_loads", "reactions"}
    assert back.extras["driving_loads"][:, 0].tolist() == [1.5, 2.5, 3.5]
    assert back.extra_labels == res.extra_labels


def test_an_extra_named_like_a_results_array_is_refused(tmp_path):
    res = _with_driving_loads()
    res.extras["q"] = res.extras.pop("reactions")
    with pytest.raises(ValueError, match="extra.s. q have the name of a Results array"):
        write_results(res, tmp_path, "bad", formats=("npz",))


# -- the texts, value by value (issue 23: the writers format whole tables at once) -----------

def expected_files(res, model=None) -> dict:
    """file name -> the text the writers must produce, built value by value (repr of
    every float, the csv module for every CSV row) from the shared column layout."""
    import io

    from dames_core.io.results_files import QUANTITIES, tables
    tabs = tables(res, model)
    note = [f"PARTIAL results: {res.message or 'the run stopped early'}"] if res.partial else []

    def rows(data):
        for row in data.tolist():
            first = (str(int(row[0])) if res.time_label == "iteration" and
                     float(row[0]).is_integer() else repr(row[0]))
            yield [first] + [repr(x) for x in row[1:]]
    out = {}
    for name, number, what in QUANTITIES:
        if name not in tabs:
            continue
        labels, data = tabs[name]
        text = "".join(f"; {n}\n" for n in note)
        text += f"; DAMES {res.kind} analysis, file {number}: {what}\n"
        if number == 6 and res.kind == "static":
            text += "; element P1 P2 P3 P4 P5 P6\n"
            for row in data:
                text += f"; t = {float(row[0])!r}\n"
                for k, lab in enumerate(labels[1::6]):
                    text += lab.split("_e", 1)[1] + " " + " ".join(
                        repr(float(x)) for x in row[1 + 6 * k: 7 + 6 * k]) + "\n"
        else:
            text += "; " + " ".join(labels) + "\n"
            text += "".join(" ".join(r) + "\n" for r in rows(data))
        out[f"F.BK{number}"] = text
    for name, (labels, data) in tabs.items():
        buf = io.StringIO()
        buf.write("".join(f"# {n}\n" for n in note))
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(labels)
        w.writerows(rows(data))
        out[f"F_{name}.csv"] = buf.getvalue()
    return out


def _variants():
    res = made()[0].build()
    res.coordinate_names = ['phi "a", b', "phi2"]        # a header the csv module quotes
    yield "inverse", res, None
    b, _ = made(kind="kinematic", with_X=False)           # NaN columns left out
    yield "kinematic", b.build(partial=True, message="stopped at t = 0.01"), None
    yield "equilibrium", made(kind="equilibrium")[0].build(), None
    b, _ = made(kind="static", n=2, nel=5)
    yield "static", b.build(), read_model(__import__("conftest").thesis_deck("ex6"))


@pytest.mark.parametrize("name, res, model", list(_variants()), ids=lambda v: v
                         if isinstance(v, str) else "")
def test_every_file_is_byte_identical_to_formatting_value_by_value(name, res, model, tmp_path):
    want = expected_files(res, model)
    written = write_results(res, tmp_path, "F", formats=("bk", "csv"), model=model)
    assert sorted(p.name for p in written) == sorted(want)
    for p in written:
        assert p.read_bytes() == want[p.name].encode(), p.name


def test_a_static_frame_run_writes_what_value_by_value_gives(tmp_path):
    from bench import frames
    from dames_core import api
    model = frames.frame_model(*frames.frame_size(300))
    res = api.run(model)
    want = expected_files(res, model)
    for p in write_results(res, tmp_path, "F", formats=("bk", "csv"), model=model):
        assert p.read_bytes() == want[p.name].encode(), p.name
