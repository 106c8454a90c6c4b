"""`python -m metatune` is the `metatune` command."""

import sys

from metatune.cli import main

sys.exit(main())
