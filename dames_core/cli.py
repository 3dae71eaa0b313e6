"""The ``dames`` command: check a model, run its analysis, convert between formats.

Exit codes: 0 done, 1 bad model or file, 2 bad usage, 3 the analysis failed
(or was stopped; the partial results are written then).
"""
from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from . import api
from .errors import AnalysisFailure, Cancelled, DamesError, LanguageError, ModelError, \
    Problem, UsageError
from .analyses.forward import FORMULATIONS
from .integrators import ADAPTIVE_METHODS, INTEGRATORS
from .io import model_format
from .io.results_files import FORMATS, write_results
from .lang import derivative_report
from .mechanism import MechanismFileError
from .validate import validate

EXIT_OK, EXIT_BAD_MODEL, EXIT_USAGE, EXIT_FAILED = 0, 1, 2, 3


def main(argv=None) -> int:
    api.limit_blas_threads()   # a time step's systems are small: BLAS threads slow them
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:          # argparse: 2 on bad usage, 0 after --help
        return int(exc.code or 0)
    try:
        return args.command(args)
    except DamesError as exc:
        _error(str(exc))
        return exc.exit_code
    except OSError as exc:
        name = f"{exc.filename}: " if exc.filename else ""
        _error(f"{name}{exc.strerror or exc}")
        return EXIT_BAD_MODEL
    except KeyboardInterrupt:
        _error("interrupted")
        return EXIT_FAILED


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dames", description="DAMES - Dynamic Analysis of "
                                "MEchanical Systems (planar mechanisms of elastic line elements)")
    sub = p.add_subparsers(dest="name", required=True, metavar="{check,run,convert,study}")

    c = sub.add_parser("check", help="load and validate a model, print every problem")
    c.add_argument("model", help="a deck (.dat) or a project (.dames)")
    c.set_defaults(command=_check)

    r = sub.add_parser("run", help="run the model's analysis and write the results")
    r.add_argument("model", help="a deck (.dat) or a project (.dames)")
    r.add_argument("--out", metavar="DIR", help="where to write (default: next to the model)")
    r.add_argument("--format", default=",".join(FORMATS), type=_formats,
                   help=f"comma-separated result formats from {','.join(FORMATS)} "
                        f"(default: all)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--integrator", choices=INTEGRATORS,
                   help="forward dynamics: the time integrator (default: the project's)")
    r.add_argument("--method", choices=ADAPTIVE_METHODS,
                   help="forward dynamics, adaptive integrator: the solve_ivp method")
    r.add_argument("--formulation", choices=FORMULATIONS,
                   help="forward dynamics: reduced equations of motion or the thesis's "
                        "gross-motion procedure")
    r.add_argument("--rtol", type=float, help="relative tolerance of the adaptive integrator")
    r.add_argument("--atol", type=float, help="absolute tolerance of the adaptive integrator")
    r.add_argument("--tolerance", type=float, help="Newton tolerance")
    r.add_argument("--output-every", dest="output_every", type=int, metavar="N",
                   help="keep every N-th output step (and the last): long runs, small files")
    r.add_argument("--modes", type=int, metavar="K",
                   help="the K lowest natural frequencies and mode shapes at every output "
                        "step (FNAME_frequencies.csv) and the quasi-static check")
    r.add_argument("--quasi-static-ratio", dest="quasi_static_ratio", type=float,
                   metavar="R", help="warn when f1 is below R times the motion's highest "
                                     "frequency (default 5)")
    r.set_defaults(command=_run)

    v = sub.add_parser("convert", help="convert between decks, projects and mechanism files "
                                           "(by extension)")
    v.add_argument("source", help="the model to read (.dat, .dames or .toml)")
    v.add_argument("target", help="the file to write (.dat, .dames or .toml: a mechanism "
                                  "file, from a mechanism description)")
    v.set_defaults(command=_convert)

    from .study.cli import add_parser as add_study   # (docs/studies.md)
    add_study(sub)
    return p


def _formats(text: str) -> tuple:
    chosen = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in chosen if f not in FORMATS]
    if bad or not chosen:
        raise argparse.ArgumentTypeError(f"unknown format(s) {', '.join(bad) or text!r}; "
                                         f"choose from {','.join(FORMATS)}")
    return chosen


# -- check ------------------------------------------------------------------------------------

def _check(args) -> int:
    try:
        model = api.load(args.model)
    except MechanismFileError as exc:   # a mechanism file: every problem, each at its line
        for p in exc.problems:
            print(problem_line(p, args.model))
        print(f"{args.model}: {len(exc.problems)} error(s)")
        return EXIT_BAD_MODEL
    problems = validate(model)     # the code's compile errors included
    errors = [p for p in problems if p.severity == "error"]
    if not errors and model.settings.check_derivatives:
        # hand-written derivatives against the sympy-derived ones, at the initial state
        q = np.array(model.initial_coordinates(), float)
        qd = np.array(model.initial_velocities(), float)
        try:
            problems += [Problem("code", None, None, text.removeprefix("#uscons: "),
                                 severity="warning", section="uscons")
                         for text in derivative_report(model, 0.0, q, qd)
                         if not text.startswith("#uscons: nothing was derived")]
        except LanguageError as exc:   # the derived derivatives fail at the initial state:
            # a bad model the run's first step would meet (exit 1, not a failed analysis)
            problems.append(Problem("code", None, None, exc.message, "error",
                                    (exc.section or "uscons").lstrip("#"), exc.line,
                                    exc.column))
            errors = [p for p in problems if p.severity == "error"]
    for p in problems:
        print(problem_line(p, args.model))
    c = model.char
    if model.mechanism is not None:
        m = model.mechanism
        print(f"{args.model}: {m.dof} degree{'s' * (m.dof != 1)} of freedom ({m.explanation})")
    print(f"{args.model}: {model.kind} analysis, {c.nel} elements, {c.nl} loops, {c.nco} "
          f"coordinates, {c.nj} joints: {len(errors)} error(s), "
          f"{len(problems) - len(errors)} warning(s)")
    return EXIT_BAD_MODEL if errors else EXIT_OK


def problem_line(p: Problem, path) -> str:
    """How ``dames check`` prints a problem of the model read from ``path``
    (docs/errors.md): placed by the problem's fields, never by parsing its text.

    ``FILE:#SECTION:LINE:COL: error: what`` for a code problem at a line of its section,
    ``FILE:LINE:COL: error: record, field F: what`` for one at a line of the file (a deck's
    record), ``error: record, field F: what`` (or ``error: #SECTION: what``) without a line.
    """
    if p.line is None:
        return str(p)
    place = f"{p.line}" + (f":{p.column}" if p.column is not None else "")
    if p.section is not None:
        return f"{path}:#{p.section}:{place}: {p.severity}: {p.message}"
    return f"{path}:{place}: {p.severity}: {p.where()}: {p.message}"


# -- run --------------------------------------------------------------------------------------

def _run(args) -> int:
    path = Path(args.model)
    model = api.load(path)
    problems, assembly = api.prepare(model)
    if assembly is None:
        raise ModelError([p for p in problems if p.severity == "error"])
    for p in problems:     # the model's warnings (an indeterminate structure ...): said once
        print(f"dames: {problem_line(p, args.model)}", file=sys.stderr)
    out_dir = Path(args.out) if args.out else path.parent
    options = {k: getattr(args, k) for k in ("integrator", "method", "formulation", "rtol",
                                             "atol", "tolerance", "output_every", "modes",
                                             "quasi_static_ratio")
               if getattr(args, k) is not None}
    bar = _ProgressBar(disabled=args.quiet)
    met = []
    try:
        try:
            with _ctrl_c_cancels() as cancel, _numpy_warnings_summed(met):
                results = api.run(assembly, progress=bar.update, cancel=cancel, **options)
        finally:
            bar.close()
            if met:
                print(f"dames: warning: the run met floating-point overflow or invalid "
                      f"values {len(met)} time(s) (first: {met[0]})", file=sys.stderr)
    except DamesError as exc:
        bar.close()
        # a failed or stopped run (an EvaluationError may carry partial results too)
        if isinstance(exc, (AnalysisFailure, Cancelled)) or getattr(exc, "partial", None):
            return _stopped(exc, model, out_dir, path.stem, args.format)
        raise
    finally:
        bar.close()
    written = write_results(results, out_dir, path.stem, args.format, model)
    print(_summary(path, results, _listing(written, path.stem), out_dir))
    return EXIT_OK


@contextlib.contextmanager
def _numpy_warnings_summed(met):
    """numpy's RuntimeWarnings (overflow, invalid value) of a run go to ``met``, for one
    line to the user instead of Python's warning text with source lines."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        try:
            yield
        finally:
            met.extend(str(w.message) for w in caught
                       if issubclass(w.category, RuntimeWarning))
    # warnings of other categories go on to the user as usual
    for w in caught:
        if not issubclass(w.category, RuntimeWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


@contextlib.contextmanager
def _ctrl_c_cancels():
    """The first Ctrl+C stops the run at its next step, keeping what was computed (a
    KeyboardInterrupt inside a step would end the analysis and lose it); a second one
    interrupts at once."""
    asked = threading.Event()

    def handler(signum, frame):
        if asked.is_set():
            raise KeyboardInterrupt
        asked.set()
    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:           # not the main thread: no signals here
        yield asked.is_set
        return
    try:
        yield asked.is_set
    finally:
        signal.signal(signal.SIGINT, previous)


def _stopped(exc: DamesError, model, out_dir: Path, fname: str, formats) -> int:
    """A failed or stopped run: say what and where, keep what was computed."""
    _error(str(exc))
    for key, value in (getattr(exc, "details", None) or {}).items():
        print(f"  {key}: {value}", file=sys.stderr)
    partial = getattr(exc, "partial", None)
    if partial is not None and partial.n > 0:
        partial.partial = True
        partial.message = partial.message or str(exc)
        written = write_results(partial, out_dir, fname, formats, model)
        print(f"partial results ({partial.n} step(s)) written: {_listing(written, fname)} "
              f"in {out_dir}", file=sys.stderr)
    return exc.exit_code


def _summary(path: Path, results, written: str, out_dir: Path) -> str:
    label = results.time_label
    span = (f" from {label} = {results.t[0]:.6g} to {results.t[-1]:.6g}" if results.n else "")
    text = (f"{path.name}: {results.kind} analysis, {results.n} "
            f"{'iteration(s)' if results.kind == 'equilibrium' else 'step(s)'}{span}.")
    if results.message:
        text += f" {results.message}."
    text += f" Wrote {written} into {out_dir}."
    if results.warnings:
        text += f" {len(results.warnings)} warning(s):\n" + "\n".join(
            f"  warning: {w}" for w in results.warnings)
    return text


def _listing(paths: list, fname: str) -> str:
    """'ex4.BK# (1, 2, 4), 9 CSV tables (ex4_*.csv), ex4.npz': short, whatever was written."""
    bk = [p.suffix[3:] for p in paths if p.suffix.upper().startswith(".BK")]
    csvs = [p.name for p in paths if p.suffix == ".csv"]
    parts = [f"{fname}.BK# ({', '.join(bk)})"] if bk else []
    if csvs:
        parts.append(f"{len(csvs)} CSV tables ({fname}_*.csv)" if len(csvs) > 1 else csvs[0])
    parts += [p.name for p in paths if p.suffix == ".npz"]
    return ", ".join(parts)


class _ProgressBar:
    """A tqdm bar on stderr that shows itself only when a run takes more than a moment,
    and only on a terminal: a log or a pipe gets no bar (the summary on stdout says what
    was done), as a bar's carriage returns would leave its fragments there.

    Closed, it leaves nothing behind: tqdm's ``leave=False`` erases its line (the width
    the bar used, so a narrower terminal after a resize is still cleared).
    """

    DELAY = 0.5   # seconds from the start of the run

    def __init__(self, disabled: bool, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.disabled = disabled or not _is_terminal(self.stream)
        self.bar = None
        self.start = time.monotonic()
        self.note = ""

    def update(self, p) -> None:
        if self.disabled:
            return
        if p.note and p.note != self.note:   # said at once and once: the bar may never show
            self.note = p.note
            if self.bar is not None:
                self.bar.write(f"dames: {p.note}", file=sys.stderr)
            else:
                print(f"dames: {p.note}", file=sys.stderr, flush=True)
        if self.bar is None:
            if time.monotonic() - self.start < self.DELAY:
                return
            from tqdm import tqdm
            self.bar = tqdm(total=p.total, file=self.stream, mininterval=0.2, unit="step",
                            leave=False, dynamic_ncols=True)
        if p.time is not None:
            self.bar.set_postfix_str(f"t={p.time:.4g}", refresh=False)
        self.bar.update(p.step - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.stream.flush()
            self.bar = None


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):   # no isatty, or a closed stream
        return False


# -- convert ----------------------------------------------------------------------------------

def _convert(args) -> int:
    for name in (args.source, args.target):
        model_format(name)       # an unknown extension is a usage error, before any work
    if Path(args.source).resolve() == Path(args.target).resolve():
        raise UsageError("the source and the target are the same file")
    model = api.load(args.source)
    if model_format(args.target) == "mechanism":
        _write_mechanism(model, args.source, args.target)
    else:
        api.save(model, args.target)
    print(f"converted {args.source} -> {args.target}")
    return EXIT_OK


def _write_mechanism(model, source, target) -> None:
    """The model's mechanism description as a TOML mechanism file (atomically): a
    deck, or a project of records only, has none to write."""
    from .io.atomic import atomic_write_text
    from .mechanism.write import to_toml
    if model.mechanism is None:
        raise UsageError(f"{source} holds records only, no mechanism description: it "
                         f"cannot be written as a mechanism file (.toml); convert it to a "
                         f"project (.dames) or a deck (.dat)")
    atomic_write_text(target, to_toml(model.mechanism.data))


def _error(message: str) -> None:
    print(f"dames: error: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
