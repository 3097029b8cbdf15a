import sys

from mjxbal.experiments.cli import main

sys.exit(main())
