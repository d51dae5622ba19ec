"""Ride comfort and road holding on ISO 8608 roads: the ISO 2631-1 weightings (:mod:`.iso2631`), the
metrics of one run (:mod:`.metrics`), one run of an FMU (:mod:`.run`), the BPR/FAV/passive comparison
(:mod:`.compare`), its plots."""
