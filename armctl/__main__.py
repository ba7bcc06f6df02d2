"""``python -m armctl``: the same as the ``armctl`` command."""
from armctl.cli import run

if __name__ == "__main__":
    run()
