"""The balance strategies (paper III-V), one module each behind the interface of
:mod:`pushlab.sim.strategy`; they read the simulation through :mod:`pushlab.sim.state`."""
