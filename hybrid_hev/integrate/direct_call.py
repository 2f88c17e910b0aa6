"""Calls into compiled code that skip numba's type dispatch after the first.

Calling a numba dispatcher first works out the numba type of every argument to pick the machine code
for them. For the powertrain's parameter tuple (about 450 numbers in nested named tuples) that takes
about 22 µs, four times the rest of a call of the flow. The event loop calls into compiled code at
every event and every integration stretch, so a :class:`DirectCall` picks the machine code once, at its
first call, and afterwards calls that code's entry point, which only converts the arguments.

The entry point converts the arguments by the types it was compiled for and does not check them, so
a :class:`DirectCall` is for one caller that passes arguments of the same types at every call:
:class:`hybrid_hev.simulate.Simulation` keeps one per run. Each call still compares the arrays'
dtypes, dimensions and layout and the other arguments' classes with the first call's (about 2 µs)
and goes through the dispatcher when they differ, so that other arguments give the right result,
not a misread one.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DirectCall"]


class DirectCall:
    """``dispatcher(*args)`` on the first call; the entry point of the machine code it chose after,
    for arguments of the first call's kinds."""

    def __init__(self, dispatcher):
        self._dispatcher = dispatcher
        self._call = None
        self._kinds = None

    def __call__(self, *args):
        if self._call is not None and _kinds(args) == self._kinds:
            return self._call(*args)
        result = self._dispatcher(*args)
        if self._call is None:
            self._call, self._kinds = _entry_point(self._dispatcher, args), _kinds(args)
        return result


def _kinds(args) -> tuple:
    return tuple((a.dtype, a.ndim, a.flags.c_contiguous) if type(a) is np.ndarray else type(a) for a in args)


def _entry_point(dispatcher, args):
    """The entry point of the dispatcher's machine code for the types of ``args``; the dispatcher
    itself if it cannot be told which that is."""
    overloads = dispatcher.overloads
    if len(overloads) == 1:  # the call just made compiled or loaded the code for these types: it is this one
        return next(iter(overloads.values())).entry_point
    compiled = overloads.get(tuple(dispatcher.typeof_pyval(a) for a in args))
    return dispatcher if compiled is None else compiled.entry_point
