"""One-question probes: each module's docstring states its question and where its answer is
recorded (results/probes/, results/speed/, results/profile/, docs/speed.md). None is part of
the pipeline (experiments/reproduce.py); retired probes and their answers:
results/probes/README.md, "Retired probes"."""
