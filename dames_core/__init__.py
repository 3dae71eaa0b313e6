"""DAMES core: the headless model, files, language and solvers.

    >>> import dames_core
    >>> model = dames_core.load("examples/fourbar.dames")
    >>> results = dames_core.run(model)
"""
from .api import Progress, iterate, load, run, save
from .assembly import Assembly, prepare
from .errors import (AnalysisFailure, Cancelled, DamesError, FileFormatError, LanguageError,
                     ModelError, NotImplementedAnalysis, Problem, UsageError)
from .model import Model
from .results import Results

__version__ = "0.1.0"

__all__ = ["load", "run", "save", "iterate", "prepare", "Assembly", "Progress", "Model", "Results", "DamesError",
           "FileFormatError", "LanguageError", "ModelError", "AnalysisFailure", "Cancelled",
           "NotImplementedAnalysis", "Problem", "UsageError"]
