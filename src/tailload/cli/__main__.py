"""``python -m tailload.cli``: the ``tailload`` command."""

import sys

from tailload.cli import main_cli

sys.exit(main_cli())
