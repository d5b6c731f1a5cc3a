"""NetCDF-4 files written with h5py directly, laid out as h5netcdf lays them out for xarray.

``xarray.Dataset.to_netcdf(engine="h5netcdf")`` spends most of its time in h5netcdf's
Python layer (about 15 ms per variable on a slow machine: every dimension, attribute
and dimension-scale operation looks its HDF5 objects up again). :func:`netcdf4_bytes`
makes the same file with the same h5py calls, in the same order, without that layer:

- the dataset goes through xarray's own writing pipeline (``dump_to_store``: name and
  attribute checks, coordinate and CF encoding, the NetCDF-4 string coders), into a
  small store (:class:`_Store`) that does what ``xarray.backends.h5netcdf_`` and
  h5netcdf do for it;
- every dimension first gets a placeholder dimension scale (``>f4``, ``NAME`` "This is a
  netCDF dimension but not a netCDF variable."), replaced by its coordinate variable
  when there is one (references detached and attached again, as h5netcdf does), so the
  objects, the order of links and attributes, ``_Netcdf4Dimid``,
  ``_Netcdf4Coordinates``, ``DIMENSION_LIST`` and ``REFERENCE_LIST`` come out as
  h5netcdf's;
- ``_FillValue``, chunking, gzip, shuffle and fletcher32 as h5netcdf passes them to h5py;
  ``_NCProperties`` in NetCDF-4's ``version=2`` form, naming this writer.

Only what this writer knows is written: anything else (unlimited or empty dimensions,
groups, enumerations, booleans, complex numbers, fixed-length strings, byte strings,
attribute types other than text and numbers, other filters, dask arrays) raises
:class:`Unsupported` before a file is returned, and
:func:`tailload.results.files.dataset_bytes` then writes with h5netcdf (as it does when
anything else goes wrong here). The layout is h5netcdf 1.9's; other versions of h5netcdf
order a variable's attributes differently, and 1.8 also gives every variable a
``_Netcdf4Dimid``: files that read the same.
``tests/test_netcdf4_writer.py`` walks both files with h5py and compares every object,
attribute, HDF5 type, filter, fill value, dimension scale and data bit.
"""

from __future__ import annotations

import io
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

import tailload

if TYPE_CHECKING:
    import h5py
    import xarray

__all__ = ["Unsupported", "Variable", "arrays_bytes", "netcdf4_bytes"]

#: The ``NAME`` of a dimension scale that is no variable, as netCDF-C and h5netcdf write it.
NOT_A_VARIABLE = b"This is a netCDF dimension but not a netCDF variable."

#: Variable and attribute dtypes written here (native byte order only).
_NUMBERS = frozenset(
    np.dtype(t) for t in ("i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "f4", "f8")
)

#: Attribute names h5netcdf reserves (it refuses to write them).
_RESERVED = frozenset(
    (
        "REFERENCE_LIST",
        "CLASS",
        "DIMENSION_LIST",
        "NAME",
        "_Netcdf4Dimid",
        "_Netcdf4Coordinates",
        "_nc3_strict",
        "_NCProperties",
    )
)

#: The keys of :attr:`Variable.encoding` that :func:`arrays_bytes` writes.
_ENCODING = frozenset(("dtype", "zlib", "complevel"))

#: The storage types a float variable can be cast to (:attr:`Variable.encoding`).
_FLOATS = frozenset((np.dtype("f4"), np.dtype("f8")))

#: The h5py keywords h5netcdf's xarray store passes on (others are never passed).
_FILTERS = ("compression", "compression_opts", "shuffle", "chunks", "fletcher32")


class Unsupported(Exception):
    """The dataset needs something this writer does not write (the message says what)."""


def netcdf4_bytes(ds: xarray.Dataset) -> memoryview:
    """The NetCDF-4 file ``ds.to_netcdf(engine="h5netcdf")`` gives, made with h5py.

    Parameters
    ----------
    ds : xarray.Dataset
        Data in memory (numpy arrays).

    Returns
    -------
    memoryview
        The file's bytes.

    Raises
    ------
    Unsupported
        The dataset needs a feature this writer does not write; nothing is returned, and
        the caller writes it another way.
    ValueError, TypeError
        As ``to_netcdf`` raises them (invalid names or attributes, from xarray's checks).
    """
    try:
        import h5py
        from xarray.backends.common import WritableCFDataStore
        from xarray.backends.h5netcdf_ import (
            _encode_nc4_variable,
            _extract_h5nc_encoding,
            _get_datatype,
        )
        from xarray.backends.writers import (
            _sanitize_unlimited_dims,
            _validate_attrs,
            _validate_dataset_names,
            dump_to_store,
        )
    except ImportError as exc:  # another xarray or no h5py: h5netcdf writes the file
        raise Unsupported(f"xarray or h5py internals not available ({exc})") from None
    if tuple(int(p) for p in h5py.__version__.split(".")[:2]) < (3, 7):
        raise Unsupported("h5py older than 3.7 (h5netcdf would not track the creation order)")
    if ds.encoding.get("unlimited_dims"):
        raise Unsupported("unlimited dimensions")
    for name, var in ds.variables.items():
        if not isinstance(var.data, np.ndarray):
            raise Unsupported(f"variable {name!r} is not a numpy array")
    _validate_dataset_names(ds)
    _validate_attrs(ds, "h5netcdf", False)
    unlimited = _sanitize_unlimited_dims(ds, None)
    if unlimited:
        raise Unsupported("unlimited dimensions")

    class Store(_Store, WritableCFDataStore):
        def encode_variable(self, variable: Any, name: Any = None) -> Any:
            return _encode_nc4_variable(variable, name=name)

        def prepare_variable(
            self, name: str, variable: Any, check_encoding: bool = False, unlimited_dims: Any = None
        ) -> tuple[Any, Any]:
            dtype = _get_datatype(variable, nc_format="NETCDF4", raise_on_invalid_encoding=False)
            encoding = _extract_h5nc_encoding(variable, raise_on_invalid=False)
            return self.create_variable(name, variable, dtype, encoding)

    buffer = io.BytesIO()
    with h5py.File(buffer, "w", track_order=True) as f:
        store = Store(f)
        dump_to_store(ds, store, _Writer(), encoding={}, unlimited_dims=unlimited)
        store.finish()
    return buffer.getbuffer()


@dataclass(frozen=True)
class Variable:
    """A variable given as plain data, for :func:`arrays_bytes`.

    Attributes
    ----------
    dims : tuple of str
        Its dimensions, one per axis of ``data``.
    data : ndarray
        Numbers or text (see :func:`arrays_bytes`).
    attrs : mapping
        Its attributes (text and numbers).
    encoding : mapping
        How it is stored, as xarray's ``encoding`` of a variable: ``dtype``
        (``"float32"`` or ``"float64"``, for float data: stored cast to it), ``zlib``
        (bool) and ``complevel`` (0..9); empty (the default): as the data is,
        uncompressed.
    """

    dims: tuple[str, ...]
    data: NDArray[Any]
    attrs: Mapping[str, Any] = field(default_factory=dict)
    encoding: Mapping[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, ...]:
        """The shape of ``data``."""
        return tuple(np.shape(self.data))


def arrays_bytes(variables: Mapping[str, Variable], attrs: Mapping[str, Any]) -> memoryview:
    """The file ``xarray.Dataset(variables, attrs=attrs).to_netcdf(engine="h5netcdf")`` gives,
    made with h5py, without xarray.

    For numpy data, as xarray encodes it: floats (``float64``, ``float32``; fill value
    NaN), integers (native byte order; no fill value) and text (``numpy.str_`` arrays;
    variable-length UTF-8 strings, no fill value); floats stored as float32 and zlib
    compression as the variable's ``encoding`` asks. A variable named as its one dimension is
    that dimension's coordinate. Variables are written in the order given: xarray's order
    is the data variables, then the coordinates. ``tests/test_netcdf4_writer.py`` compares
    the file with xarray's.

    Parameters
    ----------
    variables : mapping of str to Variable
        The variables, in the file's order.
    attrs : mapping
        Global attributes (text and numbers).

    Returns
    -------
    memoryview
        The file's bytes.

    Raises
    ------
    ValueError
        Another dtype, sizes that disagree.
    Unsupported
        An attribute, dimension or encoding this writer does not write.
    """
    import h5py

    sizes: dict[str, int] = {}
    for name, var in variables.items():
        data = np.asarray(var.data)
        if data.dtype not in _NUMBERS and data.dtype.kind != "U":
            raise ValueError(f"variable {name!r}: dtype {data.dtype}, not numbers or text")
        if len(var.dims) != data.ndim:
            raise ValueError(f"variable {name!r}: {len(var.dims)} dimensions for {data.ndim} axes")
        for dim, size in zip(var.dims, data.shape):
            if sizes.setdefault(dim, int(size)) != size:
                raise ValueError(
                    f"variable {name!r}: dimension {dim!r} of size {size}, not {sizes[dim]}"
                )
        unknown = set(var.encoding) - _ENCODING
        if unknown:
            raise Unsupported(f"variable {name!r}: encoding {', '.join(sorted(unknown))}")
        stored = var.encoding.get("dtype")
        if stored is not None and (data.dtype.kind != "f" or np.dtype(stored) not in _FLOATS):
            raise Unsupported(f"variable {name!r}: {data.dtype} stored as {stored!r}")
    buffer = io.BytesIO()
    with h5py.File(buffer, "w", track_order=True) as f:
        store = _Store(f)
        for key, value in attrs.items():
            store.set_attribute(key, value)
        for dim, size in sizes.items():
            store.set_dimension(dim, size)
        writer = _Writer()
        for name, var in variables.items():
            data = np.asarray(var.data)
            encoding = dict(var.encoding)
            stored = encoding.pop("dtype", None)
            if stored is not None:  # as xarray's CF encoding: the values cast to it
                data = data.astype(np.dtype(stored), copy=False)
            dtype: Any = data.dtype
            if dtype.kind == "U":  # as xarray's string coder: str objects, variable length
                data, dtype = data.astype(object), str
            extra = {"_FillValue": np.nan} if data.dtype.kind == "f" else {}
            plain = Variable(var.dims, data, {**var.attrs, **extra})
            dset, source = store.create_variable(name, plain, dtype, encoding)
            writer.add(source, dset)
        store.finish()
    return buffer.getbuffer()


class _Writer:
    """Writes each variable's data as soon as it is created (as xarray's ``ArrayWriter``
    does for numpy arrays)."""

    def add(self, source: Any, target: h5py.Dataset, region: Any = None) -> None:
        if region is not None:  # pragma: no cover - to_netcdf passes none
            raise Unsupported("region writes")
        data = np.asarray(source)
        if data.dtype == target.dtype and data.dtype in _NUMBERS and data.shape == target.shape:
            if data.size:  # the whole array in one call, as ``target[...] = data`` does
                import h5py

                target.id.write(h5py.h5s.ALL, h5py.h5s.ALL, np.ascontiguousarray(data))
        else:
            target[...] = data


class _Store:
    """What xarray's h5netcdf store and h5netcdf do to a new file, as plain h5py calls.

    Parameters
    ----------
    f : h5py.File
        A new, empty file opened with ``track_order=True``.
    """

    def __init__(self, f: h5py.File) -> None:
        import h5py

        self._h5py = h5py
        self.f = f
        self.dimids: dict[str, int] = {}  # dimension name -> _Netcdf4Dimid, in order
        self.sizes: dict[str, int] = {}
        self.scales: dict[str, h5py.Dataset] = {}  # the placeholder, then the coordinate
        # the (variable, axis) pairs attached to each scale, in the order of its REFERENCE_LIST
        self.attached: dict[str, list[tuple[h5py.Dataset, int]]] = {}
        self.variables: set[str] = set()

    # -- what xarray asks a store ------------------------------------------------------
    def get_dimensions(self) -> dict[str, int]:
        return dict(self.sizes)

    def get_parent_dimensions(self) -> dict[str, int]:
        return {}

    def set_attribute(self, key: str, value: Any) -> None:
        self._set_attribute(self.f, key, value)

    def set_dimension(self, name: str, length: int, is_unlimited: bool = False) -> None:
        if is_unlimited:
            raise Unsupported(f"unlimited dimension {name!r}")
        if "/" in name:
            raise Unsupported(f"dimension name {name!r} with a slash")
        if length == 0:
            raise Unsupported(f"empty dimension {name!r}")
        if name in self.sizes:  # pragma: no cover - xarray sets each once
            raise Unsupported(f"dimension {name!r} set twice")
        dimid = len(self.dimids)
        self.dimids[name] = dimid
        self.sizes[name] = int(length)
        placeholder = self.f.create_dataset(
            name, shape=(int(length),), dtype=">f4", track_order=True
        )
        placeholder.attrs["_Netcdf4Dimid"] = np.array(dimid, dtype=np.int32)
        placeholder.make_scale(NOT_A_VARIABLE + f"{int(length):10}".encode("ascii"))
        self.scales[name] = placeholder
        self.attached[name] = []

    def create_variable(
        self, name: str, variable: Any, dtype: Any, encoding: dict[str, Any]
    ) -> tuple[h5py.Dataset, Any]:
        """Create one variable as ``H5NetCDFStore.prepare_variable`` and h5netcdf's
        ``create_variable`` do; returns the dataset and the data to write into it."""
        if "/" in name:
            raise Unsupported(f"variable name {name!r} with a slash")
        if name in self.variables or (name in self.f and name not in self.sizes):
            raise Unsupported(f"variable {name!r} twice")  # pragma: no cover
        if name.startswith("_nc4_non_coord_"):
            raise Unsupported(f"variable name {name!r}")
        attrs = variable.attrs.copy()
        fillvalue = attrs.pop("_FillValue", None)
        if dtype is str:
            dtype = self._h5py.string_dtype()  # what h5py.special_dtype(vlen=str) gives
            if fillvalue is not None:
                raise Unsupported(f"variable {name!r}: text with a fill value")
        else:
            dtype = np.dtype(dtype)
            if dtype not in _NUMBERS or dtype.metadata or not dtype.isnative:
                raise Unsupported(f"variable {name!r}: dtype {dtype}")
        dims = tuple(variable.dims)
        if len(set(dims)) != len(dims):
            raise Unsupported(f"variable {name!r}: a dimension twice in {dims}")
        # a variable named as a dimension it is not the coordinate of: stored under another
        # name, as netCDF-C and h5netcdf do (netCDF readers drop the prefix)
        clash = name in self.sizes and (name not in dims or (len(dims) > 1 and dims[0] != name))
        h5name = "_nc4_non_coord_" + name if clash else name
        coordinate = name in self.sizes and not clash
        if coordinate and dims != (name,):
            raise Unsupported(f"variable {name!r}: a coordinate of several dimensions")
        if clash and h5name in self.f:
            raise Unsupported(f"variable {name!r}: {h5name!r} exists")
        for dim in dims:
            if dim not in self.sizes:  # pragma: no cover - set_dimensions made them all
                raise Unsupported(f"variable {name!r}: unknown dimension {dim!r}")
        shape = tuple(self.sizes[d] for d in dims)
        if tuple(variable.shape) != shape:  # pragma: no cover - xarray checks the sizes
            raise Unsupported(f"variable {name!r}: shape {variable.shape} != {shape}")

        kwargs = self._filters(name, encoding) if shape else {}
        chunks = kwargs.pop("chunks", None)
        h5fill = None
        if fillvalue is not None:
            h5fill = np.array(fillvalue).astype(dtype)

        refs: list[tuple[h5py.Dataset, int]] = []
        if coordinate:  # replace the placeholder scale; its references are attached again
            refs = self.attached[name]
            placeholder = self.scales[name]
            for var, axis in refs:
                if var.ndim == 1:
                    # what H5DSdetach_scale does to a variable left with no scale: delete its
                    # DIMENSION_LIST (the placeholder's REFERENCE_LIST goes with it, below)
                    del var.attrs["DIMENSION_LIST"]
                else:
                    var.dims[axis].detach_scale(placeholder)
            del placeholder
            del self.f[name]
        dset = self.f.create_dataset(
            h5name, shape, dtype=dtype, chunks=chunks, fillvalue=h5fill, track_order=True, **kwargs
        )
        self.variables.add(name)
        coord_ids = np.array([self.dimids[d] for d in dims], "int32")
        if clash and len(coord_ids) >= 1:
            # h5netcdf sets it before it attaches the scales, then once more after them
            dset.attrs["_Netcdf4Coordinates"] = coord_ids
        if coordinate:
            dset.attrs["_Netcdf4Dimid"] = np.array(self.dimids[name], dtype=np.int32)
            dset.make_scale(name)
            self.scales[name] = dset
            for var, axis in refs:
                var.dims[axis].attach_scale(dset)
        else:
            for axis, dim in enumerate(dims):
                dset.dims[axis].attach_scale(self.scales[dim])
                self.attached[dim].append((dset, axis))
        if len(coord_ids) >= 1:
            dset.attrs["_Netcdf4Coordinates"] = coord_ids
        if h5fill is not None:
            self._set_attribute(dset, "_FillValue", dset.dtype.type(h5fill))
        for key, value in attrs.items():
            self._set_attribute(dset, key, value)
        return dset, variable.data

    def finish(self) -> None:
        """Write ``_NCProperties``, as h5netcdf does when it closes a new file."""
        h5py = self._h5py
        props = (
            f"version=2,tailload={tailload.__version__},"
            f"hdf5={h5py.version.hdf5_version},h5py={h5py.__version__}"
        )
        self.f.attrs["_NCProperties"] = np.array(
            props, dtype=h5py.string_dtype(encoding="ascii", length=len(props))
        )

    # -- helpers -----------------------------------------------------------------------
    def _filters(self, name: str, encoding: dict[str, Any]) -> dict[str, Any]:
        """The h5py keywords of a variable's encoding, as xarray's h5netcdf store makes them."""
        if encoding.pop("zlib", False):
            encoding.setdefault("compression", "gzip")
        complevel = encoding.pop("complevel", 0)
        if complevel != 0:
            encoding.setdefault("compression_opts", complevel)
        encoding["chunks"] = encoding.pop("chunksizes", None)
        kwargs = {key: encoding[key] for key in _FILTERS if key in encoding}
        if kwargs.get("compression") == "zlib":  # h5netcdf's alias
            kwargs["compression"] = "gzip"
        compression = kwargs.get("compression")
        if compression not in (None, "gzip"):
            raise Unsupported(f"variable {name!r}: compression {compression!r}")
        opts = kwargs.get("compression_opts")
        if opts is not None and not (isinstance(opts, (int, np.integer)) and 0 <= opts <= 9):
            raise Unsupported(f"variable {name!r}: compression_opts {opts!r}")
        for key in ("shuffle", "fletcher32"):
            if key in kwargs and not isinstance(kwargs[key], (bool, np.bool_, type(None))):
                raise Unsupported(f"variable {name!r}: {key} {kwargs[key]!r}")
        chunks = kwargs.get("chunks")
        if chunks is not None and not (
            isinstance(chunks, Iterable)
            and all(isinstance(c, (int, np.integer)) and c > 0 for c in chunks)
        ):
            raise Unsupported(f"variable {name!r}: chunks {chunks!r}")
        return kwargs

    def _set_attribute(self, obj: h5py.HLObject, key: Hashable, value: Any) -> None:
        """Set an attribute as h5netcdf's ``Attributes.__setitem__`` does (NetCDF-4)."""
        if not isinstance(key, str) or key in _RESERVED:
            raise Unsupported(f"attribute name {key!r}")
        if isinstance(value, str):
            obj.attrs[key] = value  # a variable-length UTF-8 string, as h5py writes str
            return
        if isinstance(value, (bool, np.bool_)) or isinstance(value, (bytes, Mapping)):
            raise Unsupported(f"attribute {key!r}: {type(value).__name__}")
        array = np.asarray(value)
        if array.dtype not in _NUMBERS or array.dtype.metadata or array.ndim > 1 or array.size == 0:
            raise Unsupported(f"attribute {key!r}: {array.dtype} of shape {array.shape}")
        if np.isscalar(value):
            value = np.atleast_1d(value)
        obj.attrs[key] = value

    def sync(self) -> None:  # pragma: no cover - xarray's store interface
        pass

    def close(self, **kwargs: Any) -> None:  # pragma: no cover - xarray's store interface
        pass
