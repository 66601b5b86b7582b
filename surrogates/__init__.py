"""Neural residual surrogates for UBET (in progress; see the surrogate issue)."""
