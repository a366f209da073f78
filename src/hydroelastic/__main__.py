"""``python -m hydroelastic``: the command line."""
import sys

from hydroelastic.cli import main

sys.exit(main())
