"""Trained agents shipped with sparus-gym (model zips with model cards and a checksum manifest)."""
