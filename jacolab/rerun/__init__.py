"""Rerunning stored evidence: ``jacolab reproduce``, ``jacolab golden`` and its ``--update``.

Owns every path that runs a lab again to prove a stored record or golden reference: it reruns
with :mod:`jacolab.run` and hands both records to :mod:`jacolab.compare`, which only compares.
May import ``compare``, ``run`` and below; never rich or matplotlib (see ``report``).
"""
