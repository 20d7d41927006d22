"""Long-horizon memory benchmark (paper Algorithm 1); same as ``omniact bench memory``.

    python benchmarks/memory.py [--quick] [--cases FILE] [--out DIR]
"""

import sys

from omniact_bench.benchmarks.memory import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
