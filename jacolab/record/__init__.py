"""The EvidenceRecord: pydantic models, strict-JSON io, migrations, consistency, validation.

Owns: what a record holds and how it is written (atomically, never overwritten) and read back
(the one loader, :func:`jacolab.record.io.load_record`, with every consistency check). May import
``spec`` (a record's config is a resolved spec) and the bottom modules; never PyBullet.
"""
