"""The signals a run is driven by, as functions of time: references, the water, expressions of t.

``references`` (the reference trajectories and their jets), ``environment`` (currents,
disturbances, waves, sensor errors), ``expressions`` (user text parsed without evaluating
anything).  They import nothing of auvsim but the manifest and :mod:`auvsim.libm`.
"""
