"""sloshlab.robots."""
