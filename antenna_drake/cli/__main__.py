import sys

from antenna_drake.cli import main

sys.exit(main())
