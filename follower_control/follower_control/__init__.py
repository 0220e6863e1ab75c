"""PI velocity controller node (eqs. 5-9) and differential-drive wheel commands (eq. 14)."""
