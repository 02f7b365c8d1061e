"""sloshlab.vision."""
