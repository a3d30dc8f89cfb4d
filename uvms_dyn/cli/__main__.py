"""``python -m uvms_dyn.cli``: the ``uvms`` command."""

from uvms_dyn.cli import console

console()
