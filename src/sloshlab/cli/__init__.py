"""Command-line interface: parses, converts units and delegates to the library."""
