"""Signal that YADE has started (writes argv[1]), then wait: for tests that look at a running process."""

import sys
import time

with open(sys.argv[1], "w") as f:
    f.write("ready\n")
time.sleep(float(sys.argv[2]) if len(sys.argv) > 2 else 30.0)
