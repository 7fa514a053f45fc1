"""``python -m sklearn_qann``: run the study (see :mod:`sklearn_qann.study`)."""

import sys

from .study._cli import console_main

if __name__ == "__main__":
    sys.exit(console_main())
