"""Robustness studies: survival on random rough terrain with Wilson intervals, digital
inputs, sensor noise and delay (`python -m slom_mj.robust`)."""
from .survival import Study, summarise, wilson

__all__ = ["Study", "summarise", "wilson"]
