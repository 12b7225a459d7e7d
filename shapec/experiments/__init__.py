"""Experiments: sweeps of seeded runs over shapes, robot counts, algorithms and placements.

``spec`` describes a sweep and expands it into run specs with stable keys (read from TOML by
``spec_file``, from command-line flags by ``spec_flags``), ``worker`` runs one spec in a worker
process, ``table`` keeps the results CSV (one fsynced row per finished run), ``sweep`` drives
local processes or a Dask cluster (``dask_backend``), ``aggregate`` summarises rows per group,
``report`` writes markdown and figures, ``execute`` runs an A* plan in the DAM's physics world.
"""
