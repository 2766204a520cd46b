"""``python -m slowfast`` is the ``slowfast`` command."""

import sys

from .cli import main

sys.exit(main())
