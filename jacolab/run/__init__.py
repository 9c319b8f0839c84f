"""Running a lab: motion sources, the one monitor loop, events, assembly into a record.

Owns: the per-tick loop (:mod:`jacolab.run.monitor`), the scripted sweep source, threshold
events and failure labels, provenance, and the one assembler from measurements to an
EvidenceRecord. May import ``servo``, ``crosscheck``, ``record``, ``spec``, ``robot``,
``kinematics``; never ``compare``, ``report`` or ``cli``.
"""
