"""Trinh, Vu & Nguyen (2021): critic-only OADP + nonlinear DOB on a 2-DOF arm (spec oadp-dob-2dof-arm.md)."""
