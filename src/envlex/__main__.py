import sys

from envlex.cli import main

sys.exit(main())
