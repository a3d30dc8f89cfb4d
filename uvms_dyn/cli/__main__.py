"""``python -m uvms_dyn.cli``: the ``uvms`` command."""

import sys

from uvms_dyn.cli import main

sys.exit(main())
