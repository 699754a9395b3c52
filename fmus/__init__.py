"""FMU adapter: pythonfmu co-simulation slaves generated from the component declarations,
the FMU build and the SSP 1.0 export (docs/fmu.md).
"""

# This file is copied into every FMU: keep it free of imports.
