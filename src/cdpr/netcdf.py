"""NetCDF-4 files written through h5netcdf alone: the file xarray's
``Dataset.to_netcdf(engine="h5netcdf")`` writes for NumPy arrays, without importing xarray
and Dask (which take about 1.1 s of a process that writes one run's result: ``cdpr run``).
``tests/test_results.py`` compares the two files object by object.

As xarray encodes them: floating-point variables get a ``_FillValue`` of NaN, integers and
strings none; strings are variable-length UTF-8; a dimension without a variable of its name
is a netCDF dimension only.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from typing import Any

import numpy as np

Variable = tuple[tuple[str, ...], np.ndarray, Mapping[str, Any]]
"""A variable: its dimensions, its values and its attributes."""


def bytes_of(variables: Mapping[str, Variable], attrs: Mapping[str, Any]) -> memoryview:
    """The bytes of a NetCDF-4 file of ``variables`` (written in this order; the dimensions
    numbered in the order the variables first name them, as xarray does) and the global
    ``attrs``, built in memory."""
    import h5netcdf
    import h5py

    dimensions: dict[str, int] = {}
    for dims, values, _ in variables.values():
        for name, size in zip(dims, np.shape(values), strict=True):
            dimensions.setdefault(name, size)
    buffer = io.BytesIO()
    with h5netcdf.File(buffer, "w") as file:
        file.dimensions = dimensions
        for name, (dims, values, attributes) in variables.items():
            values = np.asarray(values)
            if values.dtype.kind == "U":
                dtype, fill, values = h5py.string_dtype(), None, values.astype(object)
            else:
                dtype, fill = values.dtype, (np.nan if values.dtype.kind == "f" else None)
            variable = file.create_variable(name, dims, dtype=dtype, fillvalue=fill)
            variable[...] = values
            variable.attrs.update(attributes)
        file.attrs.update(attrs)
    return buffer.getbuffer()
