"""`python -m mjxbal.bench`: env steps per second of mjxbal's own jitted training loop
against native MuJoCo (`mujoco.batch.Batch`) on the same model, at several batch sizes."""
