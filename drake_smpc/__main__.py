"""``python -m drake_smpc`` is the ``drake-smpc`` command."""

import sys

from drake_smpc.cli import main

sys.exit(main())
