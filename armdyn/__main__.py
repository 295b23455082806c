"""``python -m armdyn`` is the ``armdyn`` command."""

import sys

from armdyn.cli import main

sys.exit(main())
