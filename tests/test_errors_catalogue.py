"""docs/errors.md, entry by entry: each error is triggered for real (through `dames`, or
the desktop program for the GUI entries) and its printed message must match the
catalogue's text (``<...>`` stands for a varying part) with the catalogue's exit code.
Every entry has a trigger here and every trigger an entry."""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
CATALOGUE = ROOT / "docs" / "errors.md"
ENTRY = re.compile(r"^### (?P<id>[A-Z]+-[A-Z0-9-]+)\n+Message: `(?P<msg>.+)`\n"
                   r"Exit code: (?P<code>\d|none \(GUI\))$", re.M)


def entries() -> dict:
    return {m["id"]: (m["msg"], m["code"]) for m in ENTRY.finditer(CATALOGUE.read_text())}


def template_regex(text: str) -> re.Pattern:
    parts = re.split(r"<[^<>]+>", text)
    return re.compile(".+?".join(re.escape(p) for p in parts))


# -- building the bad inputs ------------------------------------------------------------
PORTAL = (EXAMPLES / "portal-frame.dat").read_text()
FOURBAR = json.loads((EXAMPLES / "fourbar.dames").read_text())
CHAR_LINE = "3 0 0 4 0 0 2 8 9.81 2.1e11 0 0"


FOURBAR_TOML = (EXAMPLES / "fourbar.toml").read_text()   # a shipped mechanism file


def deck(tmp, text, name="bad.dat"):
    p = tmp / name
    p.write_text(text)
    return p


def project(tmp, change=None, text=None, name="bad.dames", raw=None):
    p = tmp / name
    if raw is not None:
        p.write_bytes(raw)
        return p
    d = json.loads(json.dumps(FOURBAR))
    if change:
        change(d)
    p.write_text(text if text is not None else json.dumps(d))
    return p


def model_file(tmp, change, base="fourbar.dames"):
    m = api.load(EXAMPLES / base)
    change(m)
    p = tmp / "bad.dames"
    api.save(m, p)
    return p


def with_code(section, text, base="fourbar.dames"):
    return lambda tmp: ["check", str(model_file(tmp, lambda m: setattr(m.code, section, text),
                                                base))]


def char(**values):
    names = ["nel", "nl", "nco", "nj", "dt", "tt", "kd", "ntf", "gr", "el", "nvm", "npc"]
    words = CHAR_LINE.split()
    for k, v in values.items():
        words[names.index(k)] = str(v)
    return PORTAL.replace(CHAR_LINE, " ".join(words))


def failing_run(make):
    def trigger(tmp):
        p = tmp / "bad.dames"
        api.save(make(), p)
        return ["run", str(p), "--quiet", "--out", str(tmp)]
    return trigger


def _partial_cases():
    """The failing models that tests/test_partial_results.py runs (one home: tests/models.py)."""
    import models
    return models


def _set(path, value):
    def change(d):
        obj = d
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return change


def _clamped_rocker(m):
    """The four-bar in inverse dynamics with its rocker's ground pin a clamp."""
    m.char.kd = 1
    m.elements[2].N = [10, 10, 10, 8, 5, 6]


TRIGGERS = {
    # files
    "FILE-EXTENSION": lambda t: ["check", str(deck(t, PORTAL, "model.txt"))],
    "MECHANISM-TOML-SYNTAX": lambda t: ["check", str(deck(t, 'title = "x"\n[points\n',
                                                          "bad.toml"))],
    "MECHANISM-UNKNOWN-NAME": lambda t: ["check", str(deck(t, FOURBAR_TOML.replace(
        'points = ["D", "C"]', 'points = ["D", "Q"]'), "bad.toml"))],
    "MECHANISM-DEGREES-OF-FREEDOM": lambda t: ["check", str(deck(t, FOURBAR_TOML.replace(
        'points = ["B", "C", "P"]', 'points = ["B", "E", "P"]\n[links.coupler2]\n'
        'points = ["E", "C"]')
        .replace('D = [0.4, 0.0]', 'D = [0.4, 0.0]\nE = [0.2, 0.25]'), "bad.toml"))],
    "MECHANISM-DISCONNECTED": lambda t: ["check", str(deck(t, FOURBAR_TOML.replace(
        'D = [0.4, 0.0]', 'D = [0.4, 0.0]\nE = [1.0, 1.0]\nF = [1.2, 1.0]') +
        '[links.loose]\npoints = ["E", "F"]\n', "bad.toml"))],
    "MECHANISM-EXPRESSION": lambda t: ["check", str(deck(t, FOURBAR_TOML.replace(
        '"2*pi*tm + 0.5"', '"2*pi*tm + 0.5 + 0*angle(rod)"'), "bad.toml"))],
    "FILE-MISSING": lambda t: ["check", str(t / "missing.dat")],
    "DECK-END": lambda t: ["check", str(deck(t, PORTAL.split("2 4.0 0")[0]))],
    "DECK-NOT-A-NUMBER": lambda t: ["check", str(deck(t, char(gr="abc")))],
    "DECK-NOT-FINITE": lambda t: ["check", str(deck(t, char(el="nan")))],
    "DECK-TOO-LARGE": lambda t: ["check", str(deck(t, char(el="1e999")))],
    "DECK-NOT-AN-INTEGER": lambda t: ["check", str(deck(t, char(nel="1.5")))],
    "DECK-COUNT-TOO-LARGE": lambda t: ["check", str(deck(t, char(nel=10**9)))],
    "DECK-COUNT-NEGATIVE": lambda t: ["check", str(deck(t, char(nvm=-1)))],
    "DECK-NPC-OVER-NCO": lambda t: ["check", str(deck(t, char(npc=1)))],
    "DECK-EXTRA-NUMBERS": lambda t: ["check", str(deck(t, PORTAL.replace(
        "4 0 0 3 1 2 -3", "4 0 0 3 1 2 -3 7 7")))],
    "DECK-SECOND-SECTION": lambda t: ["check", str(deck(t, PORTAL + "\n#usload\nreturn\n#end\n"))],
    "DECK-NO-END": lambda t: ["check", str(deck(t, PORTAL.rsplit("#end", 1)[0]))],
    "PROJECT-NOT-JSON": lambda t: ["check", str(project(t, text='{"format_version": 1,'))],
    "PROJECT-NOT-UTF8": lambda t: ["check", str(project(t, raw=b'{"title": "\xff"}'))],
    "PROJECT-NEWER": lambda t: ["check", str(project(t, _set(["format_version"], 2)))],
    "PROJECT-NO-VERSION": lambda t: ["check", str(project(t, lambda d: d.pop("format_version")))],
    "PROJECT-UNKNOWN-KEY": lambda t: ["check", str(project(t, _set(["colour"], "red")))],
    "PROJECT-WRONG-TYPE": lambda t: ["check", str(project(t, _set(["characteristic", "nel"],
                                                                 "five")))],
    "PROJECT-NOT-FINITE": lambda t: ["check", str(project(
        t, _set(["elements", 0, "cl"], float("nan"))))],
    # the model
    "MODEL-COUNT": lambda t: ["check", str(model_file(t, lambda m: setattr(m.char, "nel", 6)))],
    "MODEL-NO-JOINT": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m.elements[0], "nii", 9)))],
    "MODEL-LOOP-OPEN": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m.loops[0], "elements", [1, 2, -4])))],
    "MODEL-PATH-BROKEN": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m.joints[2], "path", [2])))],
    "MODEL-EQUATIONS": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m.code, "uscons", "ntc=0\nnsc=0\nreturn\n")))],
    "MODEL-NEGATIVE": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m.elements[0], "ar", -1.0)))],
    "MODEL-ESTIMATES": lambda t: ["check", str(model_file(
        t, lambda m: m.estimates.append(0.0)))],
    "MODEL-KD": lambda t: ["check", str(model_file(t, lambda m: setattr(m.char, "kd", 7)))],
    "MODEL-DT": lambda t: ["check", str(model_file(t, lambda m: setattr(m.char, "dt", 0.0)))],
    "MODEL-TOO-MANY-STEPS": lambda t: ["run", "--quiet", str(model_file(
        t, lambda m: setattr(m.char, "dt", 1e-12)))],
    "MODEL-RESULTS-TOO-LARGE": lambda t: ["run", "--quiet", str(model_file(
        t, lambda m: setattr(m.char, "dt", 1.0 / 9e6)))],
    "MODEL-LOOP-DEPENDENT": lambda t: ["check", str(model_file(
        t, _repeated_loop, "ex5-3r-robot.dames"))],
    "MODEL-SINGULAR-START": lambda t: ["check", str(model_file(
        t, lambda m: setattr(m, "estimates", [0.0, 0.0, 0.0])))],
    "MODEL-RESTRAINED-NUMBER": lambda t: ["check", str(model_file(   # 11 meant as active
        t, lambda m: setattr(m.elements[0], "N", (11, 10, 10, 3, 1, 2))))],
    "MODEL-LOOSE-ELEMENT": lambda t: ["check", str(model_file(t, _loose_brace))],
    "MODEL-INDETERMINATE": lambda t: ["check", str(model_file(t, _clamped_rocker))],
    # the language
    "LANG-FIRST-STEP": with_code("uscons", "ntc=1\nnsc=0\ntc(99999999999999999999)=ti(1)\n"
                                           "return\n"),
    "LANG-ROW-NEVER-ASSIGNED": with_code("uscons", "ntc=1\nnsc=0\nif(tm>5)\n"
                                                   "tc(1)=2*pi*tm+0.5-ti(1)\nendif\nreturn\n"),
    "LANG-CHARACTER": with_code("uscons", "ntc=1\nnsc=0\ntc(1)=ti_1\nreturn\n"),
    "LANG-UNKNOWN-NAME": with_code("uscons", "ntc=1\nnsc=0\ntc(1)=tii(1)\nreturn\n"),
    "LANG-NO-LABEL": with_code("uscons", "ntc=1\nnsc=0\ngoto 30\ntc(1)=ti(1)\nreturn\n"),
    "LANG-NO-ENDIF": with_code("uscons", "ntc=1\nnsc=0\nif(tm>0)\ntc(1)=ti(1)\nreturn\n"),
    "LANG-WRONG-SECTION": with_code("usload", "tc(1)=1\nreturn\n"),
    "LANG-NESTED": with_code("usload", "usl(1)=" + "(" * 50 + "1" + ")" * 50 + "\nreturn\n"),
    "LANG-LINE-TOO-LONG": with_code("usload", "usl(1)=" + "+".join(["1"] * 6000) + "\n"),
    "LANG-READ-ONLY": with_code("usload", "tm=1\nreturn\n"),
    # analyses (exit 3, partial results written)
    "RUN-DOMAIN": failing_run(lambda: _partial_cases().fourbar_with("+0*sqrt(0.505-tm)")),
    "RUN-DIVISION": failing_run(lambda: _partial_cases().fourbar_with(
        "+1/(0.3-tm)-1/(0.3-tm)", derive=False)),
    "RUN-NOT-FINITE": failing_run(lambda: _partial_cases().fourbar_with(
        "+(exp(400*tm)*exp(400*tm)-exp(400*tm)*exp(400*tm))", derive=False)),
    "RUN-ENDLESS-GOTO": failing_run(lambda: _partial_cases().robot_loaded_by(
        "10:\nif(tm>0.3)\ngoto 10\nendif\nreturn\n")),
    "RUN-SINGULAR-POSITION": failing_run(lambda: _partial_cases().slider_driven_to(
        _partial_cases().DEAD_CENTRE)),
    "RUN-NEWTON": failing_run(lambda: _partial_cases().slider_driven_to(0.41)),
    "RUN-ZERO-LENGTH": failing_run(lambda: _partial_cases().cam_follower_shrinking()),
    "RUN-INTEGRATOR": failing_run(lambda: _partial_cases().pendulum_driven_by("1/(0.1-tm)")),
    "RUN-MECHANISM": lambda t: ["run", "--quiet", "--out", str(t), str(model_file(
        t, lambda m: [setattr(e, "ami", 0.0) for e in m.elements], "portal-frame.dat"))],
    "RUN-STATE-NOT-FINITE": failing_run(lambda: _runaway_pendulum()),
    "RUN-PRIMARY-MASS": failing_run(lambda: _massless_pendulum()),
    "RUN-QUASI-STATIC": lambda t: ["run", "--quiet", "--out", str(t), "--modes", "2",
                                   str(model_file(t, _limp_fourbar))],
    # usage
    "USAGE-FORMAT": lambda t: ["run", str(EXAMPLES / "fourbar.dames"), "--format", "xls"],
    "USAGE-SAME-FILE": lambda t: ["convert", str(deck(t, PORTAL)), str(t / "bad.dat")],
    "USAGE-INTEGRATOR": lambda t: ["run", "--quiet", "--out", str(t),
                                   str(EXAMPLES / "ex1a-pendulum-free.dames"),
                                   "--integrator", "euler"],
    "USAGE-OUTPUT-EVERY": lambda t: ["run", "--quiet", "--out", str(t),
                                     str(EXAMPLES / "fourbar.dames"), "--output-every", "0"],
    # design studies (`dames study`, docs/studies.md)
    "STUDY-FILE": lambda t: ["study", str(study_file(t, "[optimise]\nminimize = \"lift\"\n")),
                             "--out", str(t / "out")],
    "STUDY-PARAMETER": lambda t: ["study", str(study_file(t, vary='"points.Q.x"')),
                                  "--out", str(t / "out")],
    "STUDY-MODEL-CHANGED": lambda t: _changed_model_resume(t),
    "STUDY-NO-SERIES": lambda t: ["study", str(study_file(t, measure="range(y_Q)")), "--out",
                                  str(t / "out"), "--workers", "1", "--quiet"],
}


def study_file(tmp, extra="", vary='"points.D.x"', measure="range(y_P)"):
    """A one-variant study of the four-bar (its mechanism file, 10 steps)."""
    (tmp / "fourbar.toml").write_text(FOURBAR_TOML.replace("duration = 1.0",
                                                           "duration = 0.1"))
    p = tmp / "study.toml"
    p.write_text(f'model = "fourbar.toml"\n[vary]\n{vary} = {{ values = [0.4] }}\n'
                 f'[measures]\nlift = "{measure}"\n{extra}')
    return p


def _changed_model_resume(tmp):
    """A study started (its study.json written), then its model edited: --resume."""
    from dames_core.study import read_study
    from dames_core.study.run import _prepare_out
    path = study_file(tmp)
    _prepare_out(read_study(path), tmp / "out", resume=False)
    (tmp / "fourbar.toml").write_text((tmp / "fourbar.toml").read_text() + "# edited\n")
    return ["study", str(path), "--out", str(tmp / "out"), "--resume"]


def _repeated_loop(m):
    m.loops[1].elements = [-e for e in reversed(m.loops[0].elements)]   # loop 1 again


def _loose_brace(m):
    """The four-bar with a virtual brace 6 from joint 2 to the coupler point 5, at 45
    instead of 30 degrees, in no loop and no path."""
    import copy
    brace = copy.copy(m.elements[4])
    brace.ne, brace.alc = 6, 45.0
    m.elements.append(brace)
    m.char.nel = 6


def _limp_fourbar(m):
    """The four-bar's links 1000 times more slender in bending, 0.5 kg at B and C."""
    for e in m.elements[:3]:
        e.ami *= 1e-3
    m.joints[1].xma = m.joints[2].xma = 0.5


def _runaway_pendulum():
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    m.primaries[0].tiv = 1e200
    return m


def _massless_pendulum():
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    for j in m.joints:
        j.xma = j.xmoi = 0.0
    return m


GUI_TRIGGERS = {"GUI-CANNOT-OPEN", "GUI-RUN-STOPPED", "GUI-UNEXPECTED"}


def test_every_entry_has_a_trigger_and_every_trigger_an_entry():
    ids = set(entries())
    assert len(ids) >= 50
    assert ids == set(TRIGGERS) | GUI_TRIGGERS, (ids ^ (set(TRIGGERS) | GUI_TRIGGERS))


@pytest.mark.parametrize("entry", sorted(TRIGGERS))
def test_the_catalogued_message_and_exit_code(entry, tmp_path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    message, code = entries()[entry]
    argv = TRIGGERS[entry](tmp_path)
    got = dames(argv)
    out = capsys.readouterr()
    printed = out.out + out.err
    assert got == int(code), printed
    assert template_regex(message).search(printed), f"\n{message}\n---\n{printed}"
    assert "Traceback" not in printed and sys.exc_info()[0] is None


def _gui_message(entry, win, qtbot, tmp_path):
    from dames_gui import messages
    if entry == "GUI-CANNOT-OPEN":
        win.project.open_path(project(tmp_path, text="{"), ask=False)
    elif entry == "GUI-RUN-STOPPED":
        win.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
        ed = win.code_editor.editors["uscons"]       # typed in the expression editor
        ed.setPlainText(ed.toPlainText().replace(
            "tc(1)=2*pi*tm+0.5-ti(1)", "tc(1)=2*pi*tm+0.5-ti(1)+0*sqrt(0.505-tm)"))
        win.code_editor.commit("uscons")
        with qtbot.waitSignal(win.run_finished, timeout=20000):
            win.start_run()
        kept = win.doc.results          # the steps before t = 0.51 are shown, as partial
        assert kept is not None and kept.partial and kept.n == 51
        win.show_results()
        shown = win.child_windows[-1]
        assert "stopped early" in shown.statusBar().currentMessage()
        shown.close()
    else:                      # the last safety net: an exception nothing caught
        from dames_gui.app import install_error_hook
        saved = sys.excepthook
        install_error_hook(win)
        try:
            sys.excepthook(ZeroDivisionError, ZeroDivisionError("division by zero"), None)
        finally:
            sys.excepthook = saved
    return messages.last_error


@pytest.mark.parametrize("entry", sorted(GUI_TRIGGERS))
def test_the_catalogued_gui_messages(entry, main_window, qtbot, tmp_path, capsys):
    message, code = entries()[entry]
    assert code == "none (GUI)"
    title, text = _gui_message(entry, main_window, qtbot, tmp_path)
    capsys.readouterr()
    assert template_regex(message).search(f"{title}: {text}"), f"{message}\n---\n{title}: {text}"

