"""``python -m dobsim``: the ``dobsim`` command."""
from dobsim.cli import entry

if __name__ == "__main__":
    entry()
