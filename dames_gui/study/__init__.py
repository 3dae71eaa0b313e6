"""The desktop program's Study window (dames_core.study in a window)."""
from .window import StudyWindow

__all__ = ["StudyWindow"]
