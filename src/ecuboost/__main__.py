"""Allow ``python -m ecuboost``."""

import sys

from ecuboost.cli import main

sys.exit(main())
