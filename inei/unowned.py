"""Array views that compiled code does not reference-count, for the hot loops of parallel kernels.

Arrays taken out of a tuple are reference-counted with atomic operations each time; when
several threads do that on the same arrays, the counters' cache lines bounce between cores
and a parallel kernel runs no faster than a serial one. Kernels therefore hand their
tables to the hot code through :func:`unowned` views and end with :func:`keep_alive` of
the owners, so that the data outlives the views.
"""
from __future__ import annotations

from numba import carray, njit, types
from numba.extending import intrinsic, overload

from . import _numba_cache  # noqa: F401  (cache stamps cover the whole package: import before any @njit)


@intrinsic
def _address_as_pointer(typingctx, address, dtype):
    """(integer address, dtype) -> a typed pointer to it."""
    pointee = dtype.dtype
    signature = types.CPointer(pointee)(address, dtype)

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(pointee)))
    return signature, codegen


@njit(cache=True, inline="always")
def unowned(array):
    """A view of a C-contiguous ``array`` that numba does not reference-count (the caller keeps the data alive)."""
    return carray(_address_as_pointer(array.ctypes.data, array.dtype), array.shape)


def unowned_fields(bundle):
    """``bundle``, a NamedTuple of arrays (and of such NamedTuples), rebuilt from :func:`unowned` views."""


def _unowned_field(name, field_type) -> str:
    if isinstance(field_type, types.Array):
        return f"unowned(bundle.{name})"
    if isinstance(field_type, types.BaseNamedTuple):
        return f"unowned_fields(bundle.{name})"
    return f"bundle.{name}"


@overload(unowned_fields, inline="always")
def _unowned_fields(bundle):
    if not isinstance(bundle, types.BaseNamedTuple):
        return None
    fields = ", ".join(_unowned_field(name, field_type) for name, field_type in zip(bundle.fields, bundle.types))
    namespace = {"bundle_class": bundle.instance_class, "unowned": unowned, "unowned_fields": unowned_fields}
    exec(f"def implementation(bundle):\n    return bundle_class({fields})\n", namespace)
    return namespace["implementation"]


@njit(cache=True)
def keep_alive(*owners):
    """Use ``owners`` here, so that numba frees them no earlier (their :func:`unowned` views live until then)."""
    return None
