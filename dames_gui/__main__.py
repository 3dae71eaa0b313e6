"""`python -m dames_gui`: the desktop program (see dames_gui.app)."""
from .app import main

raise SystemExit(main())
