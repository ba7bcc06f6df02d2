"""``python -m armctl``: the same as the ``armctl`` command."""
from armctl.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
