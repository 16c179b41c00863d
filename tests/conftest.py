import os
import sys

import warp as wp

wp.config.quiet = True
# the tests run on the CPU; WARPSPH_TEST_DEVICE=cuda runs the same tests on a GPU
DEVICE = os.environ.get("WARPSPH_TEST_DEVICE", "cpu")
sys.path.insert(0, os.path.dirname(__file__))
