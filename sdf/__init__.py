"""Shipped SDFormat models (package data; the top-level sdf/ folder)."""
