#!/usr/bin/env python3
"""How long a cancel takes to stop a run (the add-on's Cancel button): the paper's case
run as the add-on runs it (vitrify.pipeline.jobs.Job), cancelled once inside each stage;
prints the time from the request to the end of the run. A benchmark: it asserts
nothing.

    /usr/bin/python3 scripts/cancel_latency.py
"""

import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "addon"))
from vitrify.pipeline import jobs
from vitrify import spec  # noqa: E402


def main():
    # Cancel from another thread, as the Cancel button does, some time into a stage:
    # the latency is the wait for the stage's next progress call.
    for stage, after in (("grains", 0.05), ("packing", 0.05), ("mesh", 3.0), ("bond", 0.4)):
        job = jobs.Job(spec.default_spec()).start()
        entered = None
        while not job.done:
            if job.stage == stage and entered is None:
                entered = time.perf_counter()
            if entered is not None and time.perf_counter() - entered >= after:
                t = time.perf_counter()
                job.cancel()
                job.wait()
                print(f"{stage:8s} cancelled {after:.2f} s into the stage: stopped after {job.finished - t:.3f} s "
                      f"({type(job.error).__name__})")
                break
            time.sleep(0.001)


if __name__ == "__main__":
    main()
