"""sloshlab.simulation."""
