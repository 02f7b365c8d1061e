"""sloshlab.execution."""
