"""Shipped scenario YAML files (package data)."""
