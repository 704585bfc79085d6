"""Creatures other than the dog, on the same engine: a model, its sensors, its controller's inputs
and outputs, and its tasks (docs/creatures.md). ``creatures.tasks.TASKS`` registers them; the
evolution and evaluation of ``creatures.run`` work for any creature registered there."""
