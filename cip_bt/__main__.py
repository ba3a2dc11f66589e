"""``python -m cip_bt``: the ``cip-bt`` command."""

from cip_bt.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
