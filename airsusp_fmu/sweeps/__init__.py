"""Measuring frequency responses: one frequency set on one FMU (:mod:`.measure`), the one executor that
fans units out (serial, process pool, dask: :mod:`.batch`), results against the closed forms
(:mod:`.result`), the user-facing :func:`~.sweep.sweep`, and plots that take results (:mod:`.plots`)."""
