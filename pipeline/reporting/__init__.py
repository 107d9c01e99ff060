"""Reports assembled from the stages' metrics: the paper-style comparison tables and plots."""
