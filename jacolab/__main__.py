"""``python -m jacolab``: the same as the ``jacolab`` console script."""

from jacolab.cli import main

main()
