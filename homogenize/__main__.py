"""``python -m homogenize``: see :mod:`homogenize.cli`."""
import sys

from .cli import main

sys.exit(main())
