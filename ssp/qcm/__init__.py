"""Müller, Veil & Sawodny (IFAC 2020): EKF disturbance-observer control of quasi continuum
manipulators (spec qcm-ekf-dob.md): SSP systems, direct (no-FMI) loops and reproduce."""
