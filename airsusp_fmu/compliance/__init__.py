"""Checking any FMI 2.0 co-simulation FMU and writing the FMI Cross-Check tree of the project's FMUs.

- :mod:`.check`: every contract check, :func:`~.check.run_checks` (the archive first);
- :mod:`.static`: the checks that run no instance here (archive, fmpy validation, declared ranges,
  the FMU Compliance Checker);
- :mod:`.description`: what the checks read from an FMU (checked archive, variables, exact-step claim);
- :mod:`.raw`: the one raw FMI 2.0 caller (each call's own status; the status codes);
- :mod:`.tools`: finding and running the C hosts (option, environment variable, PATH);
- :mod:`.results`: a check's result and the report;
- :mod:`.crosscheck`: the FMI Cross-Check tree.
"""
