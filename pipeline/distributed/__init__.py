"""Running past one machine: Prefect task runners (local pools or a Dask cluster) for the
fan-out stages, and torch.distributed data-parallel projector training (docs/scaling.md)."""
