import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

# The suite tests the checks themselves: `syncpath check` computes them every time, in this
# process and in the ones it starts (tests/test_check_cache.py turns the cache on).
os.environ["SYNCPATH_CHECK_CACHE"] = "off"
