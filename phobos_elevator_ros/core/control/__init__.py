"""Reel laws and feedback: the prescribed and sampled laws, commands, the controlled run."""
