"""Exceptions that survive pickling with their message and attributes.

Python pickles an exception as its class and ``args`` and rebuilds it by calling the class
with them; an exception whose ``__init__`` takes other arguments than the message it passes on
(``ScenarioError(field, value, allowed)``) then fails to unpickle, and a worker process's or a
Dask worker's error reaches the caller as a TypeError, or breaks the pool. ``PicklableError``
rebuilds without calling ``__init__``: the same ``args`` (so the same message) and the same
attributes.
"""

from __future__ import annotations


class PicklableError(Exception):
    """A base for exceptions whose ``__init__`` is not ``__init__(*args)``."""

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, self.__dict__)


def _rebuilt(cls: type[BaseException], args: tuple, state: dict) -> BaseException:
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(state)
    return error
