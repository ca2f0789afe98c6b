"""Environments of sparus-gym."""

from .sparus_msis import SparusMSISEnv

__all__ = ["SparusMSISEnv"]
