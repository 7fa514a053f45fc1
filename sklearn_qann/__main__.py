"""``python -m sklearn_qann``: run the study (see :mod:`sklearn_qann.study`)."""

import sys

from .study import main

if __name__ == "__main__":
    sys.exit(main())
