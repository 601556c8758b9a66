"""The physics layer: named queries, pushes, the trial loop and the verdict. It takes any
object with the :class:`~pushlab.sim.strategy.Strategy` interface and imports no controller."""
