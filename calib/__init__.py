"""Bayesian calibration of UBET coefficients (in progress; see the calibration issue)."""
