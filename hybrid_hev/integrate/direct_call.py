"""Calls into compiled code that skip numba's type dispatch after the first.

Calling a numba dispatcher first works out the numba type of every argument to pick the machine code
for them. For the powertrain's parameter tuple (about 450 numbers in nested named tuples) that takes
about 22 µs, four times the rest of a call of the flow. The event loop calls into compiled code at
every event and every integration stretch, so a :class:`DirectCall` picks the machine code once, at its
first call, and afterwards calls that code's entry point, which only converts the arguments.

A :class:`DirectCall` is for one caller that always passes arguments of the same types (the same
dtypes, dimensions and memory layout of arrays): :class:`hybrid_hev.simulate.Simulation` keeps one
per run, whose arrays and parameters keep their types for the whole run.
"""

from __future__ import annotations

__all__ = ["DirectCall"]


class DirectCall:
    """``dispatcher(*args)`` on the first call; the entry point of the machine code it chose after."""

    def __init__(self, dispatcher):
        self._dispatcher = dispatcher
        self._call = None

    def __call__(self, *args):
        if self._call is not None:
            return self._call(*args)
        result = self._dispatcher(*args)
        self._call = _entry_point(self._dispatcher, args)
        return result


def _entry_point(dispatcher, args):
    """The entry point of the dispatcher's machine code for the types of ``args``; the dispatcher
    itself if it cannot be told which that is."""
    overloads = dispatcher.overloads
    if len(overloads) == 1:  # the call just made compiled or loaded the code for these types: it is this one
        return next(iter(overloads.values())).entry_point
    compiled = overloads.get(tuple(dispatcher.typeof_pyval(a) for a in args))
    return dispatcher if compiled is None else compiled.entry_point
