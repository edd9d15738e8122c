"""The pipeline's stages (compute, plot) and the orchestration they share:
configs → grid → dask → zarr store → figure."""
