"""Liu, Meng, Wang 2024 (continuum arm, anti-interference control): SSP systems and reproduce."""
