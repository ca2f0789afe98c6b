"""Shipped configuration data: maps, evaluation suites and env configs (YAML)."""
