"""Running a job as checkpointed pieces (`pieces.Runner`), the push grid (`grid`), and
the generic impulse sweep that any robot's `SweepSpec` plugs into (`sweep`, `report`)."""
