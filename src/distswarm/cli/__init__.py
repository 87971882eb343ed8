"""The ``distswarm`` command line: parses, calls the library, writes files; no numerics.

One module a command family (:mod:`.run`, :mod:`.reproduce`, :mod:`.sweep`,
:mod:`.files`), what they share in :mod:`._common`, the parser in :mod:`.parser`.
Each module imports only argparse-level things at the top; the library loads
inside the command that needs it, so ``--help`` loads no heavy stack.
"""

from .parser import build_parser, main

__all__ = ["build_parser", "main"]
