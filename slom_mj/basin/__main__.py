import sys

from ..cli import entry
from .cli import main

sys.exit(entry(main))
