"""``python -m sklearn_qann``: run the study (see :mod:`sklearn_qann._cli`)."""

import sys

from ._cli import main

if __name__ == "__main__":
    sys.exit(main())
