"""Lab specs: the TOML files as written (LabSpec), merged with flags, resolved on an arm.

Owns: lab discovery (shipped labs via importlib.resources, extra folders), validation messages
that blame the right source, servo settings. May import ``robot.sources`` (presets) and the
bottom modules.
"""
