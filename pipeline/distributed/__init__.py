"""Running past one machine: :func:`~pipeline.distributed.fan_out.fan_out` (a local process pool
or a Dask cluster) for the fan-out stages, and torch.distributed data-parallel projector training (docs/scaling.md)."""
