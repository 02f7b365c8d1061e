"""sloshlab.trajectory."""
