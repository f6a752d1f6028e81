"""``python -m drake_smpc`` is the ``drake-smpc`` command."""

from drake_smpc.cli import console_main

console_main()
