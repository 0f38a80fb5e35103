"""Peak resident memory of one fresh process (run by run.py, not by hand).

usage: python memory_child.py baseline|run

baseline   imports everything a run needs (auvsim, the compiled extension,
           NumPy, xarray, tqdm), loads the scenario, evaluates its reference
           once, and does not simulate;
run        the same, then auvsim.simulate of the full benchmark scenario
           (record every step).
Prints one JSON line: maxrss_bytes (resource.getrusage), and for runs the
recorded bytes, rows and completion.
"""

import json
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import common  # noqa: E402
import numpy as np  # noqa: E402
import tqdm  # noqa: E402,F401
import xarray  # noqa: E402,F401

import auvsim  # noqa: E402
from auvsim.core.backend import get_backend  # noqa: E402

mode = sys.argv[1]
get_backend("compiled")
sc = common.scenario()
sc.exo(np.zeros(3))
out = {"mode": mode}
if mode == "run":
    ds = auvsim.simulate(sc, progress=False)
    out.update(recorded_bytes=int(ds.nbytes), rows=int(ds.sizes["time"]),
               completed=int(ds.attrs["completed"]), steps_done=int(ds.attrs["steps_done"]))
out["maxrss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
for line in Path("/proc/self/status").read_text().splitlines():
    if line.startswith("VmHWM:"):  # cross-check: the peak of this process's address space
        out["vmhwm_bytes"] = int(line.split()[1]) * 1024
print(json.dumps(out))
