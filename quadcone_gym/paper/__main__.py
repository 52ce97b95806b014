"""``python -m quadcone_gym.paper --out DIR``: see `quadcone_gym.paper.command.main`."""

import sys

from .command import main

if __name__ == "__main__":
    sys.exit(main())
