"""Modal and harmonic analyses (paper Sec. 2.4 and 4)."""
