"""Environments of sparus-gym: the single env and the native vector env, on one simulation core."""

from .sparus_msis import SparusMSISEnv
from .vector import SparusMSISVectorEnv

__all__ = ["SparusMSISEnv", "SparusMSISVectorEnv"]
