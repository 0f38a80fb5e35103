"""The command line: ``auvsim run``, ``verify``, ``reproduce``, ``campaign``, ``animate``, ``report``,
``tune``, ``generate`` (``cli``), and the commands that are more than a call: ``verify``,
``reproduce``, ``tune``.  Nothing else in auvsim imports this package.
"""
