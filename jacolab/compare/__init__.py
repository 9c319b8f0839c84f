"""Records side by side: flattening, tolerance verdicts, reproduction, golden references.

Owns: what "equivalent within tolerance" means and how a rerun proves a record. May import
``run`` (to rerun a spec), ``record`` and below; never rich or matplotlib (see ``report``).
"""
