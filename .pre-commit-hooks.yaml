# pre-commit hook for other projects: gate their FMUs and SSP archives with `dobsim check`.
# Use it from a .pre-commit-config.yaml (see README, "Gate FMUs in your CI").
- id: dobsim-check
  name: dobsim check
  description: FMI 2.0 / FMI 3.0 co-simulation FMU and SSP 1.0 / 2.0 compliance checks
  entry: dobsim check
  language: python
  files: \.(fmu|ssp)$
