import sys

from mjxbal.sweep.cli import main

sys.exit(main())
