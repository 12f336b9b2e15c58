"""Figures of fcbt data drawn with matplotlib."""
