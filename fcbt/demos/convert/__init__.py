"""Converters from other recording formats into fcbt demo datasets."""
