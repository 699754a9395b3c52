"""``python -m edtsim`` — the same as the ``edtsim`` console script."""

from edtsim.cli import entry

if __name__ == "__main__":
    entry()
