"""Many runs at once: ``jacolab sweep`` (a grid of lab runs) and ``jacolab atlas`` (a 2-D slice
of joint space), on local worker processes or a Dask cluster.

Owns: grid expansion and config hashes, the execution engines (``concurrent.futures`` process
pool, Dask distributed), sweep summaries with resume, batched singularity atlases. Sits between
``api`` and ``report`` in the layers: it drives ``run`` (each run is a pure function from a
resolved spec to a record, shipped to workers) and asks ``report`` for the summary figures; only
``cli`` and ``api`` sit above it. It neither draws nor prints itself.
"""
