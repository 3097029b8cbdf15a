import sys

from mjxbal.bench.cli import main

sys.exit(main())
