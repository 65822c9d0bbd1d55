"""Paper 001: finite-time SMC with a higher-order disturbance observer (flexible joint): SSP systems,
metrics and reproduce."""
