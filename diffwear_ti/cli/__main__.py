"""python -m diffwear_ti.cli: the command line."""

from . import main

raise SystemExit(main())
