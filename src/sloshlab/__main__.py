"""Allow ``python -m sloshlab``."""

from sloshlab.cli.main import main

raise SystemExit(main())
