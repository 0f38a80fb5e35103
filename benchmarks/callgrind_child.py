"""A minimal process for callgrind: the compiled rollout and nothing else (run by run.py).

usage: python -S callgrind_child.py CORE_SO INPUT.bin N_STEPS RECORD_EVERY SETTINGS

Loads auvsim's compiled extension module directly from CORE_SO (no NumPy,
no auvsim package import: only the standard library's array buffers), reads
the inputs written by run.py (int64 variant, int64 n, double h, x0, p, exo),
and runs one rollout of N_STEPS steps (N_STEPS = 0 gives the fixed cost to
subtract) with the run's loop settings given as a Python list literal
(auvsim.scenario.run_inputs.RunInputs.settings, read with ast.literal_eval), no
monitor.  Prints the final state.
"""

import array
import ast
import importlib.util
import struct
import sys

so, inp, n_steps, record_every = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
settings = array.array("d", ast.literal_eval(sys.argv[5]))
spec = importlib.util.spec_from_file_location("_core", so)
core = importlib.util.module_from_spec(spec)
spec.loader.exec_module(core)
with open(inp, "rb") as f:
    data = f.read()
vi, n_max, h = struct.unpack_from("qqd", data, 0)
assert n_steps <= n_max
sizes = core.sizes(vi)
nx, nexo, np_, ny, nhold = sizes["state"], sizes["exo"], sizes["param"], sizes["output"], sizes["hold"]
off = 24
x = array.array("d", data[off:off + 8 * nx]); off += 8 * nx
p = array.array("d", data[off:off + 8 * np_]); off += 8 * np_
exo = array.array("d", data[off:off + 8 * nexo * (2 * n_max + 1)])
hold = array.array("d", bytes(8 * nhold))
rows = n_steps // record_every + 2
rec_x = array.array("d", bytes(8 * nx * rows))
rec_y = array.array("d", bytes(8 * ny * rows))
det_prev = array.array("d", [0.0])
done, code, n_rec = core.rollout(variant=vi, settings=settings, p=p, x=x, hold=hold, det_prev=det_prev,
                                 n_steps=n_steps, step0=0, record_every=record_every, rec_x=rec_x, rec_y=rec_y,
                                 rows=exo)
assert done == n_steps and code == 0, (done, code)
print(done, n_rec, " ".join(repr(v) for v in x))
