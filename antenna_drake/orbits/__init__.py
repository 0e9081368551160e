"""Orbital mechanics for satellite tracking: TLEs, passes, look angles, the platform attitude of a pass."""
