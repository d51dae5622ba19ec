"""Building the FMUs: the pythonfmu kind (:mod:`.build`, which also builds both kinds on request), the
native C kind (:mod:`.native`), what both share (:mod:`.common`), and the documentation page and schematic
every FMU ships (:mod:`.fmu_docs`, :mod:`.schematic`)."""
