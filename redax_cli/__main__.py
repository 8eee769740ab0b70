"""`python -m redax_cli COMMAND [flags]`: the `redax` command."""

import sys

from redax_cli.main import main

sys.exit(main())
