import sys

from granular_rheology.cli import main

sys.exit(main())
