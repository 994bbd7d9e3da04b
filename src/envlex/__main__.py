import sys

from envlex.cli import entry

sys.exit(entry())
