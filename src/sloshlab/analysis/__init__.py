"""sloshlab.analysis."""
