"""``python -m dames_core`` is the ``dames`` command."""
import sys

from .cli import main

sys.exit(main())
