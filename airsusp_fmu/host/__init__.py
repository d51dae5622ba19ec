"""Driving one FMU through fmpy: finding it (:mod:`.locate`), one instance and its FMI status checks
(:mod:`.instance`), start values (:mod:`.start_values`), the user-facing :class:`~.fmu.FMU`, road inputs
(:mod:`.roads`), time simulation (:mod:`.simulation`), numerical settings and output files."""
