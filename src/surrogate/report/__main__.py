"""`python -m surrogate.report`: redraw the generated pages."""

from . import main

raise SystemExit(main())
