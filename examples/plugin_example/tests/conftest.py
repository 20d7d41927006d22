import sys
from pathlib import Path

# Run the example's tests without installing it (pip install -e . works too).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
