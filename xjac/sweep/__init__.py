"""Sweeps: many variants of one task planned on Dask (a LocalCluster, or any scheduler), one row each."""
