"""Basins of attraction: sweeps of closed-loop runs against step disturbances.

* `runs.py`: the unit of work (`RunSpec`, `run_one`) and a sweep's `SweepSettings`;
* `cell.py`: one cell's search over heights (`Cell`), and the runs its row needed;
* `search.py`: the basin search over the cells (`search`);
* `maps.py`: basin maps over (H, an initial deviation);
* `executors.py`: serial, process-pool and Dask executors;
* `store.py`: the resumable JSON-lines record store, and progress;
* `cli.py`: ``python -m slom_mj.basin``.
"""
from .cli import main
from .executors import DaskExecutor, Executor, PoolExecutor, SerialExecutor
from .maps import basin_map, map_dataset, write_map_png
from .runs import RunSpec, SettingsError, SweepSettings, run_one
from .search import search
from ..progress import Progress
from .store import Store, read_runs
from ..tables import to_dataframe

__all__ = ["DaskExecutor", "Executor", "PoolExecutor", "Progress", "RunSpec", "SerialExecutor", "SettingsError", "Store",
           "SweepSettings", "basin_map", "main", "map_dataset", "read_runs", "run_one", "search", "to_dataframe",
           "write_map_png"]
