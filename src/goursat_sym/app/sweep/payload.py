"""What every task of a sweep carries besides its points: the family, the quantity, the options, and the kernels.

In this process (serial, threads) the payload holds the objects themselves.  For other
processes it holds them pickled (:func:`packed`): the family as a *reference* that rebuilds
it there (:func:`family_reference`: a registered name, or a parametric ``GoursatSurface``,
which pickles by its input text and params), the quantity by name (or the user's
callable), opened once per worker process (:func:`open_payload`, kept by the blob's hash:
:func:`payload_key`).  It also names a few sample members (``warm``) that a worker evaluates
once, the first time it serves that family and quantity (:mod:`.warm`).

For workers that share no file system (Dask), the payload also carries the kernel files the
quantity needs (:class:`~goursat_sym.model.kernel_bundle.KernelBundle`): :func:`kernels_for`
evaluates the quantity once here on a few members, so that every kernel family it calls is
derived (with SymPy, here) and loaded, then collects those files.  On arrival they are
hash-checked and written into the worker's own cache *before* the family is unpickled, so the
surface the worker rebuilds finds its module by the text key and SymPy is never imported there.
"""

from __future__ import annotations

import hashlib
import pickle
import threading
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ...errors import SweepError
from ...model.families import Family, Options, SurfaceFamily, family_of, surface_family
from ...model.kernel_bundle import KernelBundle, bundle_of, install
from ...model.surface import GoursatSurface
from .quantities import quantity_name, resolve
from .warm import Sample, warm_here

__all__ = ["Payload", "local", "packed", "open_payload", "payload_key", "family_reference", "kernels_for"]


@dataclass(frozen=True)
class Payload:
    """The family, quantity and options of a sweep's tasks: as objects, or pickled in ``blob``.

    Attributes
    ----------
    family, quantity : optional
        The objects (a payload used in this process); None when ``blob`` holds them.
    options : Options
    blob : bytes, optional
        ``pickle`` of (family reference, quantity spec), opened after ``kernels`` are installed.
    kernels : KernelBundle, optional
        Kernel files to install into the worker's cache first (workers without this file system).
    warm : tuple of (member values, point jobs)
        Sample members a worker evaluates once per family and quantity before its first task of them
        (:func:`~.warm.warm_in_worker`); empty: no warm-up.
    """

    family: Family | None = None
    quantity: Any = None
    options: Options = field(default_factory=Options)
    blob: bytes | None = field(default=None, repr=False)
    kernels: KernelBundle | None = None
    warm: tuple[Sample, ...] = ()


def local(family: Family, quantity: Any, options: Options) -> Payload:
    """A payload for this process (the serial path, threads): nothing pickled."""
    return Payload(family, quantity, options)


def family_reference(given: Any, family: Family) -> Any:
    """What rebuilds ``family`` in another process: a registered name, a GoursatSurface, else the family itself.

    A :class:`SurfaceFamily` with just the quantities of its surface travels as the surface
    (its quantities are closures, which do not pickle; the surface pickles by its inputs).
    """
    if isinstance(given, str | GoursatSurface):
        return given
    if isinstance(family, SurfaceFamily) and family.base is not None:
        plain = surface_family(family.base)
        if (family.name, family.parameters, tuple(family.quantities)) == (
            plain.name,
            plain.parameters,
            tuple(plain.quantities),
        ):
            return family.base
    return family


def packed(
    given: Any,
    family: Family,
    quantity: Any,
    options: Options,
    dumps: Callable[[Any], bytes] = pickle.dumps,
    kernels: KernelBundle | None = None,
    warm: Sequence[Sample] = (),
) -> Payload:
    """A payload for other processes: (family reference, quantity) pickled with ``dumps``, or SweepError saying
    which of the two does not pickle; ``warm``: the sample members a worker evaluates first."""
    ref = family_reference(given, family)
    try:
        dumps(quantity)
    except Exception as e:
        raise SweepError(
            f"sweep quantity: expected a picklable callable for worker processes, got "
            f"{quantity_name(quantity)!r} ({type(e).__name__}: {e}). Define it at module top level, "
            "or run it in this process (workers=1, no executor)."
        ) from None
    try:
        blob = dumps((ref, quantity))
    except Exception as e:
        raise SweepError(
            f"sweep family: expected a family that pickles for worker processes, got {family.name!r} "
            f"({type(e).__name__}: {e}). Pass a registered name or a GoursatSurface with params, define "
            "the family's quantities at module top level, or run it in this process (workers=1, "
            "no executor)."
        ) from None
    return Payload(None, None, options, blob, kernels, tuple((dict(v), tuple(jobs)) for v, jobs in warm))


def payload_key(payload: Payload) -> str:
    """What names a payload's family and quantity across processes: the SHA-256 of its blob (``""`` for one of
    this process)."""
    return "" if payload.blob is None else hashlib.sha256(payload.blob).hexdigest()


_OPENED: dict[str, tuple[Family, Any]] = {}
_OPENED_MAX = 8
_LOCK = threading.Lock()


def open_payload(payload: Payload) -> tuple[Family, Any, Options]:
    """(family, resolved quantity, options) in this process: kernels installed first, the blob unpickled once."""
    if payload.blob is None:
        assert payload.family is not None
        return payload.family, resolve(payload.family, payload.quantity), payload.options
    if payload.kernels is not None:
        install(payload.kernels)
    key = payload_key(payload)
    with _LOCK:
        opened = _OPENED.get(key)
        if opened is None:
            with warnings.catch_warnings():  # the surface's own warnings were shown where it was built
                warnings.simplefilter("ignore")
                ref, spec = pickle.loads(payload.blob)
                family = family_of(ref)
            opened = (family, resolve(family, spec))
            if len(_OPENED) >= _OPENED_MAX:
                _OPENED.pop(next(iter(_OPENED)))
            _OPENED[key] = opened
    return opened[0], opened[1], payload.options


def kernels_for(family: Family, quantity: Any, options: Options, samples: Sequence[Sample]) -> KernelBundle:
    """The kernel files of the members at ``samples`` ((values, point jobs)) after evaluating the quantity once on
    each, here (:func:`~.warm.warm_here`): what a worker without this cache needs.

    A member or a value that fails here is left to the worker (which reports it with its point);
    warnings are dropped (the workers' are reported).
    """
    return bundle_of(warm_here(family, resolve(family, quantity), options, samples))
