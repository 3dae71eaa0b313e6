"""scipy's ODE solver classes, without the rest of ``scipy.integrate``.

``from dames_core import scipy_ode as integrate`` then ``getattr(integrate, "DOP853")``
gives scipy's own class (the reference integrator of forward dynamics,
:func:`dames_core.integrators.integrate`).  Why not ``scipy.integrate``: its package
imports quadrature, boundary value problems and with them scipy.optimize and
scipy.special, about 0.7 s of a new process's CPU, which a forward run never uses
(issue 20, "the first run": most of a small model's run).

The explicit Runge-Kutta classes (DOP853, RK45, RK23) are scipy's files
``scipy/integrate/_ivp/{base,common,rk,dop853_coefficients}.py``, run under a private
package name (``_dames_scipy_ivp``) whose own ``__init__`` is not run (it imports every
solver, LSODA the whole of scipy.integrate): the same code, so the same steps, to the
bit.  Where that layout is not found (another scipy), where ``scipy.integrate`` is
imported already, and for Radau, BDF and LSODA, the class comes from
``scipy.integrate`` itself.

``common.py`` imports ``find`` and ``coo_matrix`` from scipy.sparse, whose import (scipy's
array-API layer: numpy.f2py, numpy.testing, ...) costs ~0.25 s of CPU; only its sparse
finite-difference Jacobian (``num_jac``, the implicit solvers') calls them.  So the
private ``common`` is scipy's file with that one import line taken out and the two
names bound to stand-ins that import scipy.sparse when first called (the same code
otherwise, line for line); where the line is not found as expected, the file runs as
it is.
"""
from __future__ import annotations

import functools
import importlib
import importlib.util
import sys
from pathlib import Path

#: the classes read from scipy's files alone
EXPLICIT = ("DOP853", "RK45", "RK23")
_ALIAS = "_dames_scipy_ivp"


@functools.cache
def _explicit_module():
    """scipy's ``_ivp/rk.py`` under the private package, or None (layout not found)."""
    top = importlib.util.find_spec("scipy")
    if top is None or not top.origin:
        return None
    folder = Path(top.origin).parent / "integrate" / "_ivp"
    if not all((folder / f).is_file() for f in ("__init__.py", "rk.py", "base.py",
                                               "common.py", "dop853_coefficients.py")):
        return None
    spec = importlib.util.spec_from_file_location(
        _ALIAS, folder / "__init__.py", submodule_search_locations=[str(folder)])
    package = importlib.util.module_from_spec(spec)    # not executed: see the docstring
    sys.modules.setdefault(_ALIAS, package)
    try:
        _common_without_sparse(folder)
        return importlib.import_module(_ALIAS + ".rk")
    except Exception:       # another scipy's files: its package import stands in
        return None


#: the line of ``common.py`` that :func:`_common_without_sparse` takes out
_SPARSE_IMPORT = "from scipy.sparse import find, coo_matrix\n"


def _sparse_stand_in(name: str):
    """A function that imports scipy.sparse and calls its ``name``."""
    def call(*args, **kwargs):
        import scipy.sparse      # (num_jac's sparse branch only)
        return getattr(scipy.sparse, name)(*args, **kwargs)
    call.__name__ = name
    return call


def _common_without_sparse(folder: Path) -> None:
    """Run scipy's ``_ivp/common.py`` as the private ``common`` without its scipy.sparse
    import (see the docstring); nothing when the line is not found once."""
    name = f"{_ALIAS}.common"
    path = folder / "common.py"
    text = path.read_text(encoding="utf-8")
    if name in sys.modules or text.count(_SPARSE_IMPORT) != 1:
        return
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    module.find, module.coo_matrix = _sparse_stand_in("find"), _sparse_stand_in("coo_matrix")
    code = compile(text.replace(_SPARSE_IMPORT, "\n"), str(path), "exec")  # (same lines)
    sys.modules[name] = module
    try:
        exec(code, module.__dict__)
    except BaseException:
        del sys.modules[name]
        raise


def ivp_module(name: str):
    """scipy's module ``scipy.integrate._ivp.<name>`` (e.g. ``dop853_coefficients``)
    under the private package, or imported as usual where the layout is not found."""
    if _explicit_module() is not None:
        try:
            return importlib.import_module(f"{_ALIAS}.{name}")
        except ImportError:
            pass
    return importlib.import_module(f"scipy.integrate._ivp.{name}")


def solver(method: str):
    """scipy's OdeSolver class ``method`` (one of integrators.ADAPTIVE_METHODS)."""
    if method in EXPLICIT and "scipy.integrate" not in sys.modules:
        rk = _explicit_module()
        if rk is not None and hasattr(rk, method):
            return getattr(rk, method)
    from scipy import integrate      # the rest: the package itself
    return getattr(integrate, method)


def __getattr__(name: str):
    """``scipy_ode.DOP853`` and the like: :func:`solver` (``getattr(module, method)``
    as on ``scipy.integrate``)."""
    if name.startswith("_"):
        raise AttributeError(name)
    try:
        return solver(name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
