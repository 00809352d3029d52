"""Judging runs, ROS-free: per-run criteria and metrics, and the executor that runs many of them
in chunks over Dask."""
