"""Lab specs: TOML files as written (LabSpec), merged with flags, resolved on an arm (ResolvedSpec).

Owns: the two spec types and their resolution (``lab``), the named choices and numeric limits
(``choices``), the one declaration of every ``jacolab run`` override (``flags``), lab discovery
(``catalog``: shipped labs via importlib.resources, extra folders), servo settings (``servo``),
and validation messages that blame the right source (a flag only when it was given). May import
``robot.sources`` (presets) and the bottom modules.
"""
