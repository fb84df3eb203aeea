"""Array views that compiled code does not reference-count, for the hot loops of parallel kernels.

Arrays taken out of a tuple are reference-counted with atomic operations each time; when
several threads do that on the same arrays, the counters' cache lines bounce between cores
and a parallel kernel runs no faster than a serial one. Kernels therefore hand their
tables to the hot code through :func:`unowned` views and end with :func:`keep_alive` of
the owners, so that the data outlives the views.
"""
from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from . import _numba_cache  # noqa: F401  (cache stamps cover the whole package: import before any @njit)
from .inlined import inlined


def _without_owner(context, builder, value_type, value):
    """``value`` with the owner (meminfo) and parent of every array in it set to NULL."""
    if isinstance(value_type, types.Array):
        array = context.make_array(value_type)(context, builder, value=value)
        array.meminfo = cgutils.get_null_value(array.meminfo.type)
        array.parent = cgutils.get_null_value(array.parent.type)
        return array._getvalue()
    if isinstance(value_type, types.BaseTuple):
        for index, field_type in enumerate(value_type.types):
            field = builder.extract_value(value, index)
            value = builder.insert_value(value, _without_owner(context, builder, field_type, field), index)
    return value


@intrinsic
def unowned(typingctx, array):
    """A view of ``array`` that numba does not reference-count (the caller keeps the data alive)."""
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, arguments):
        return _without_owner(context, builder, signature.args[0], arguments[0])
    return array(array), codegen


@intrinsic
def unowned_fields(typingctx, bundle):
    """``bundle``, a NamedTuple of arrays (and of such NamedTuples), with every array an :func:`unowned` view
    (None stays None: a table the scene does not have)."""
    if not isinstance(bundle, (types.BaseNamedTuple, types.NoneType)):
        return None

    def codegen(context, builder, signature, arguments):
        return _without_owner(context, builder, signature.args[0], arguments[0])
    return bundle(bundle), codegen


@inlined()
def keep_alive(*owners):
    """Use ``owners`` here, so that numba frees them no earlier (their :func:`unowned` views live until then)."""
    return None
