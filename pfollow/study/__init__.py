"""Studies of many runs: sweeps over configuration keys (:mod:`.spec` reads the sweep file,
:mod:`.points` expands its axes), the metrics computed from each run (:mod:`.metrics`), and
their execution on a Dask cluster, local or remote, with a results table that keeps every
finished run (:mod:`.sweep`)."""
