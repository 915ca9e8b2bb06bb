import sys

from invpend_mj.app.cli import main

sys.exit(main())
