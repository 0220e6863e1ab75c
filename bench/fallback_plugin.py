"""pytest plugin for bench_detector_fallback.py --sim-tests (measuring only, never in the suite):
every follower module's ``BallDetector`` becomes the fallback variant named by the environment
variable FALLBACK_VARIANT, so the simulator tests run with it. Loaded by
``python -m pytest -p fallback_plugin`` with bench/ on PYTHONPATH."""
import os
import sys

import bench_detector_fallback as fb
import follower_core.detection as det

VARIANT = os.environ['FALLBACK_VARIANT']
ORIGINAL = det.BallDetector
for _name, _module in list(sys.modules.items()):
    if _name.startswith('follower') and getattr(_module, 'BallDetector', None) is ORIGINAL:
        _module.BallDetector = fb.VARIANTS[VARIANT]  # later imports read it from det
