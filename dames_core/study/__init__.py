"""Design studies: sweeps, tolerance Monte Carlo and optimisation of one model, on this
machine or a Dask cluster (docs/studies.md).

    >>> from dames_core.study import run_study
    >>> table = run_study("study.toml", out="study-out")   # docs/studies.md: the file
    >>> table["coupler_lift"]          # one numpy array per column

``spec`` reads the study file, ``parameters`` resolves its dotted paths into the model,
``measures`` reduces a run's series to numbers, ``run`` drives the cluster and
``optimize`` searches within the bounds.
"""
from .measures import Measure, MeasureError, Series
from .parameters import ModelSource, Parameter, ParameterError
from .run import Cluster, Stopped, StudyTable, plain_loop, read_table, run_study
from .spec import Study, StudyFileError, parse_study, read_study

__all__ = ["run_study", "read_study", "parse_study", "read_table", "plain_loop", "Study",
           "StudyTable", "StudyFileError", "Stopped", "Cluster", "Measure", "MeasureError",
           "Series", "ModelSource", "Parameter", "ParameterError"]
