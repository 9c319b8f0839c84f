"""Terminal tables and figures: the only users of rich and matplotlib.

Owns: run summaries, cross-check and servo tables, compare rendering, every PNG figure. Reads
records (``jacolab.record.models``) and compare results; never runs a lab or touches PyBullet.
"""
