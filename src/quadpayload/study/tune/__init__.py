"""``quadpayload tune``: a controller's gains searched with Optuna on training draws of the field
conditions, judged on held-out draws (docs/tuning.md)."""
