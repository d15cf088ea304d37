import sys

from .build import run

sys.exit(run())
