"""``python -m cip_bt.cli``: the ``cip-bt`` command."""

from cip_bt.cli import main

raise SystemExit(main())
