"""Showcase programs: small, self-contained demonstrations of the perception core."""
