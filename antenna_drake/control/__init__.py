"""Closed-loop control (paper Sec. 5)."""
