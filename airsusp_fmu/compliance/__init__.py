"""Checking any FMI 2.0 co-simulation FMU (:mod:`.check`: fmpy's validator, the FMU Compliance Checker,
fmusim, the FMI call sequence) and writing the FMI Cross-Check tree of the project's FMUs
(:mod:`.crosscheck`)."""
