"""FMI 2.0 co-simulation FMUs of the five components (pythonfmu), and their SSP system.

* :mod:`fmus.slave` — the one generic pythonfmu slave, :class:`~fmus.slave.EdtSlave`, that
  serves any :class:`components.contract.Component` from its declared signals, and the FMU
  variable naming scheme (:func:`~fmus.slave.scalar_variables`).  It is copied into every
  FMU, so it imports nothing but the standard library, pythonfmu, ``components`` and
  ``edtwire.layout`` / ``edtwire.loader`` (copied too).
* :mod:`fmus.build` — generates the tiny per-component slave modules and builds the FMUs.
* :mod:`fmus.modeldescription` — post-processes ``modelDescription.xml`` (units, types,
  ranges, ``InitialUnknowns``, deterministic GUID).
* :mod:`fmus.ssp` — writes an SSP 1.0 package of the five FMUs.

This ``__init__`` is copied into the FMUs too: keep it free of imports.  See docs/fmu.md.
"""
