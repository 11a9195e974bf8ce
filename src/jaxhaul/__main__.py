"""`python -m jaxhaul ...`: the `jaxhaul` command."""

import sys

from ._cli import main

sys.exit(main())
