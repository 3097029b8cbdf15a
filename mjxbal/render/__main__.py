import sys

from mjxbal.render.cli import main

sys.exit(main())
