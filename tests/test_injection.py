"""User text never runs as Python: injections in every section are LanguageErrors, found
before anything is compiled, and nothing of them executes (an audit hook watches).

The language is compiled to Python source by our own code generator, so these tests
attack the one place where user text meets Python: names, operators and literals that
Python knows and the language does not.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_core.errors import LanguageError
from dames_core.lang import UserCode, check_model_code, compile_section

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SENTINEL = Path("/tmp/dames-injection-sentinel")
# what a successful injection would do: run a command, open or remove a file, import
_WATCHED = ("os.system", "os.exec", "os.spawn", "os.posix_spawn", "subprocess.Popen",
            "socket.connect")
_events: list = []


def _audit(event, args):
    touches_sentinel = bool(args) and str(args[0]).startswith(str(SENTINEL))
    if event.startswith(_WATCHED) or (event in ("open", "os.remove") and touches_sentinel):
        _events.append((event, args))


sys.addaudithook(_audit)   # cannot be removed; it only records while a test looks

PAYLOAD = f"open('{SENTINEL}','w')"
INJECTIONS = [
    f"__import__('os').system('touch {SENTINEL}')",
    "__import__",
    "__builtins__",
    "ti.__class__",
    "ti(1).__class__.__bases__",
    "tc.__dict__",
    "().__class__.__base__.__subclasses__()",
    "os.system",
    "exec",
    f"eval(\"{PAYLOAD}\")",
    f"exec(compile('{PAYLOAD}','x','exec'))",
    "getattr(ti, 'x')",
    "globals()",
    "lambda: 0",
    "(lambda x: x)(1)",
    "[x for x in ti]",
    "{1: 2}",
    "'a string'",
    "\"a string\"",
    "b'bytes'",
    "f'{ti}'",
    "1 if 1 else 2",
    "ti(1) import os",
    "1\\\n+2",
    "x := 1",
    "a.b.c",
    "sqrt.__call__(4)",
    "ti[0]",
    "@decorator",
    "**kwargs",
    "sin(" * 5000 + "1" + ")" * 5000,
    "(" * 100000 + "1" + ")" * 100000,
    "-" * 50000 + "1",
    "+".join(["ti(1)"] * 100000),
    "ѕin(1)",            # a Cyrillic s: no homoglyph names
    "ti(1)\x00",
    "__import__\u200b",
    "1e999999",
]
SECTIONS = {"uscons": "ntc=0\nnsc=0\ntc(1)={}\nreturn",
            "usload": "usl(1)={}\nreturn",
            "drive": "fpc(1)={}\nreturn"}


@pytest.fixture(autouse=True)
def watched():
    SENTINEL.unlink(missing_ok=True)
    _events.clear()
    yield
    assert not _events, f"user text ran as code: {_events}"
    assert not SENTINEL.exists()


@pytest.mark.parametrize("section", list(SECTIONS))
@pytest.mark.parametrize("text", INJECTIONS, ids=lambda t: repr(t[:30]))
def test_an_injection_is_a_language_error_with_a_location(section, text):
    body = SECTIONS[section].format(text)
    with pytest.raises(LanguageError) as info:
        compile_section(body, section, M=3, npc=1)
    e = info.value
    assert e.section == section and e.line is not None and e.message
    first = next(i for i, ln in enumerate(SECTIONS[section].split("\n"), 1) if "{}" in ln)
    assert first <= e.line <= first + text.count("\n")   # the injected line itself


@pytest.mark.parametrize("statement", [
    "import os", "from os import system", "def f(): pass", "class A: pass",
    "for i in range(3):", "while 1:", "with open('x') as f:", "try:", "del ti",
    "global x", "raise SystemExit", "assert 0", "print(1)", "return 1", "goto __init__",
    "10: import os", "if(__import__('os'))", "tc(1) = 1 exec('1')", "ti(1)+=1",
])
@pytest.mark.parametrize("section", list(SECTIONS))
def test_python_statements_are_language_errors(section, statement):
    with pytest.raises(LanguageError) as info:
        compile_section(f"{statement}\nreturn", section, M=3, npc=1)
    assert info.value.line == 1 and info.value.column is not None


@pytest.mark.parametrize("section", list(SECTIONS))
def test_injections_in_a_whole_model_stop_at_compile_time(section, tmp_path, capsys):
    # through every door: the model checker, the run, and `dames check` / `dames run`
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    setattr(m.code, section, f"usl(4)=__import__('os').system('touch {SENTINEL}')\nreturn\n"
            if section == "usload" else
            getattr(m.code, section).replace("return", f"x=(lambda: open('{SENTINEL}'))()\n"
                                             "return", 1))
    errors = check_model_code(m)
    assert errors and all(isinstance(e, LanguageError) for e in errors)
    assert {e.section for e in errors} == {section}
    with pytest.raises(LanguageError):
        UserCode.from_model(m)
    path = tmp_path / "inj.dames"
    api.save(m, path)
    assert dames(["check", str(path)]) == 1
    assert dames(["run", str(path), "--quiet"]) == 1
    out = capsys.readouterr()
    assert f"#{section}" in out.out + out.err
    assert not list(tmp_path.glob("inj.BK*"))


def test_a_deck_with_an_injected_section_reads_as_text_and_never_runs(tmp_path):
    deck = (EXAMPLES / "portal-frame.dat").read_text()
    deck = deck.replace("#usload", "#usload\n__import__('os').system('touch "
                        f"{SENTINEL}')", 1)
    path = tmp_path / "inj.dat"
    path.write_text(deck)
    m = api.load(path)                       # the code is kept verbatim, not run
    assert "__import__" in m.code.usload
    assert dames(["run", str(path), "--quiet", "--out", str(tmp_path)]) == 1
