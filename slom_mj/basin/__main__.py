from .cli import run
from ..program import exit_program

exit_program(run())
