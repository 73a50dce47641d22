"""`python -m bodypad` is the same as the `bodypad` command."""

from bodypad.cli import main

raise SystemExit(main())
