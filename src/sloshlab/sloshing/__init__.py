"""sloshlab.sloshing."""
