"""Benchmark: the whole Dubins process the paper's implementation is compared on.

Import, 15,000 random boxes of width 4% at 7 bits (sound interval enclosure), the decomposed
reach game to [1, 1.5]^2 at any heading; one fresh process per run, on the default engine or
the one `REDAX_BDD_ENGINE` names. The sound boxes read only the names and bounds of the model,
so `redax.models.dubins.DubinsModel` stands in for the environment's simulator (no Gymnasium).
Prints the winning states, the steps and the wall and CPU seconds from the first import:

    REDAX_BDD_ENGINE=oxidd python scripts/bench_process.py
"""

import time

T0, C0 = time.perf_counter(), time.process_time()

from redax import Manager  # noqa: E402  (the imports are part of what is timed)
from redax.abstraction.samplers import RandomBoxes  # noqa: E402
from redax.models.dubins import DubinsModel, dubins_problem, dubins_sound  # noqa: E402
from redax.pipeline.stages import abstract_problem, synthesize  # noqa: E402


def main() -> None:
    mgr = Manager()
    pb = dubins_problem(7, target=((1.0, 1.5), (1.0, 1.5)), mgr=mgr)
    comps = abstract_problem(pb, DubinsModel(), RandomBoxes(15000, 0.04, seed=0),
                             dubins_sound(), executor="serial")
    r = synthesize(pb, comps, progress=False)
    print(f"{mgr.backend}: {r.winning.count():,} winning states in {r.steps} steps, "
          f"{time.perf_counter() - T0:.2f} s wall, {time.process_time() - C0:.2f} s CPU")


if __name__ == "__main__":
    main()
