"""The stepping machinery the models share: the DOP853 scheme, the block solver, the cache."""
