"""Robot batches, the multi-process pool, and the rsl-rl adapter."""
