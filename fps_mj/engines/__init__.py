"""Engines: the registry and the adapters of the reference solver and MuJoCo."""
