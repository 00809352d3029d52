"""Campaigns: grids and Monte-Carlo draws over any scenario key, run on Dask."""
