"""python -m evolution.cli: the dogevo command line."""

import sys

from . import main

sys.exit(main())
