"""Building OpenCL programs from ``kernels/`` with ``-D`` defines, cached.

Cache levels: in-process by (context, source text, options); on disk through
pyopencl's binary cache in ``$PBRVIZ_CACHE_DIR`` (default
``~/.cache/pbrviz/pyopencl``). The source text has its includes inlined
(:func:`pbrviz.kernel_source.read_source`), the generated ones (the albedo
tables) as the program's defines select them, so editing any included file or
regenerating the tables changes the key.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from pathlib import Path

import numpy as np

from .. import constants
from ..kernel_source import device_functions, read_source
from ..paths import kernel_dir
from .device import get_context, get_queue

__all__ = ["build_program", "get_kernel", "call_function", "KernelBuildError", "build_stats",
           "cache_dir", "inline_builtins", "linear_launch", "grid_launch", "LOCAL_1D", "LOCAL_2D"]

_lock = threading.Lock()
_programs: dict = {}
#: seconds spent in builds, and how many builds missed the in-process cache
build_stats = {"builds": 0, "seconds": 0.0}


class KernelBuildError(RuntimeError):
    """An OpenCL program failed to build; the message holds the compiler log.

    Examples
    --------
    >>> try:
    ...     build_program("__kernel void k(void) { oops; }", from_text=True)
    ... except KernelBuildError as e:              # the message carries the options and compiler log
    ...     print(str(e).startswith("OpenCL build of <text> failed"))
    True
    """


def cache_dir() -> Path:
    """Where built binaries are kept between processes.

    Examples
    --------
    >>> d = cache_dir()                           # under $PBRVIZ_CACHE_DIR (~/.cache/pbrviz by default)
    >>> d.name, d.is_dir()
    ('pyopencl', True)
    """
    d = Path(os.environ.get("PBRVIZ_CACHE_DIR", Path.home() / ".cache" / "pbrviz")) / "pyopencl"
    d.mkdir(parents=True, exist_ok=True)
    return d


_inline_flag: dict = {}


def inline_builtins() -> bool:
    """Whether kernels are built with ``kernels/inline.h`` (``-DPBRVIZ_INLINE_BUILTINS=1``).

    True on PoCL CPU devices, whose compiler leaves the OpenCL built-ins as
    out-of-line calls; other drivers inline their own. ``PBRVIZ_INLINE_BUILTINS=0``
    (or ``1``) in the environment overrides, e.g. to compare both builds.

    Examples
    --------
    >>> isinstance(inline_builtins(), bool)
    True
    """
    env = os.environ.get("PBRVIZ_INLINE_BUILTINS", "")
    if env in ("0", "1"):
        return env == "1"
    ctx = get_context()
    got = _inline_flag.get(id(ctx))
    if got is None:
        import pyopencl as cl

        dev = ctx.devices[0]
        got = "portable computing language" in dev.platform.name.lower() and bool(
            dev.type & cl.device_type.CPU)
        _inline_flag[id(ctx)] = got
    return got


def _options(defines: dict | None, extra: tuple[str, ...]) -> list[str]:
    d = dict(constants.cl_defines())
    d["PBRVIZ_INLINE_BUILTINS"] = "1" if inline_builtins() else "0"
    d.update(defines or {})
    opts = [f"-D{k}={v}" for k, v in sorted(d.items())]
    opts += ["-I", str(kernel_dir())]
    opts += list(extra)
    return opts


def build_program(source: str, defines: dict | None = None, options: tuple[str, ...] = (),
                  *, from_text: bool = False):
    """Build (or fetch from cache) a program from ``kernels/<source>``.

    Parameters
    ----------
    source : str
        A file name in ``kernels/`` (includes are inlined, generated ones as
        ``defines`` select them), or program text when ``from_text`` is true
        (read it with ``read_source(name, defines=defines)``).
    defines : dict, optional
        Extra ``-D`` defines (model choices, scene features); the guards of
        :mod:`pbrviz.constants` are always added.
    options : tuple of str
        Further compiler options, e.g. ``("-cl-fast-relaxed-math",)``.

    Raises
    ------
    KernelBuildError
        With the compiler log, when the program does not build.

    Examples
    --------
    >>> prg = build_program("ndf.cl")             # kernels/ndf.cl with the constants' -D guards
    >>> build_program("ndf.cl") is prg            # the second call is a dictionary look-up
    True
    >>> k = get_kernel(build_program("__kernel void twice(__global float *x) { x[0] *= 2; }",
    ...                              from_text=True), "twice")
    >>> k.function_name
    'twice'
    """
    ctx = get_context()
    # a frame asks for its programs every time: by file name that is one dict
    # look-up (no source hash, no stat); a process that edits kernel files
    # calls clear_program_cache()
    fast = None
    if not from_text:
        fast = (id(ctx), source, tuple(sorted((defines or {}).items())), tuple(options),
                os.environ.get("PBRVIZ_INLINE_BUILTINS", ""))
        prg = _fast.get(fast)
        if prg is not None:
            return prg
    import pyopencl as cl

    text = source if from_text else read_source(source, defines=defines)
    opts = _options(defines, tuple(options))
    key = (id(ctx), hashlib.sha256(text.encode()).hexdigest(), tuple(opts))
    with _lock:
        prg = _programs.get(key)
        if prg is not None:
            if fast is not None:
                _fast[fast] = prg
            return prg
        t0 = time.perf_counter()
        try:
            prg = cl.Program(ctx, text).build(options=opts, cache_dir=str(cache_dir()))
        except cl.RuntimeError as e:  # the message carries the build log
            name = "<text>" if from_text else source
            raise KernelBuildError(f"OpenCL build of {name} failed with options {' '.join(opts)}:\n{e}") from None
        build_stats["builds"] += 1
        build_stats["seconds"] += time.perf_counter() - t0
        _programs[key] = prg
        if fast is not None:
            _fast[fast] = prg
        return prg


_fast: dict = {}


def clear_program_cache() -> None:
    """Forget the in-process programs (after editing files in ``kernels/``)."""
    global _generation
    with _lock:
        _fast.clear()
        _programs.clear()
        _kernels.clear()
        _generation += 1


_generation = 0


def program_generation() -> int:
    """How many times :func:`clear_program_cache` ran: a kernel kept beside a frame's
    arguments (pbrviz.cl.fused.FusedPlan) is stale once this moves."""
    return _generation


_kernels: dict = {}

#: Every launch uses a fixed local size and a global size padded up to it (every kernel
#: stops at its own count). PoCL compiles a work-group function per kernel and local
#: size it meets, and with a local size left to it picks one from the global size: each
#: new item count then costs a compile (~0.35 s; a cold test suite met 433 local sizes
#: of eval_brdf_kernel alone), and a prime count gets local size 1 (10-20x slower).
LOCAL_1D = 64
#: the 2-D image launches (ray cast, fused frame): 8 x 4 work-items
LOCAL_2D = (8, 4)


def linear_launch(n: int, local: int = LOCAL_1D):
    """(global, local) sizes of a 1-D launch over ``n`` items, the global size padded.

    >>> linear_launch(100)
    ((128,), (64,))
    >>> linear_launch(0)            # an empty launch still has one work-group
    ((64,), (64,))
    """
    return ((-(-max(int(n), 1) // local)) * local,), (local,)


def grid_launch(width: int, height: int, local: tuple[int, int] = LOCAL_2D):
    """(global, local) sizes of a 2-D launch over ``width`` x ``height`` pixels, padded.

    >>> grid_launch(100, 30)
    ((104, 32), (8, 4))
    """
    lx, ly = local
    return ((-(-max(int(width), 1) // lx)) * lx, (-(-max(int(height), 1) // ly)) * ly), (lx, ly)


def get_kernel(program, name: str):
    """The kernel ``name`` of a built program, made once and reused (making a
    kernel object per launch is expensive, and PyOpenCL warns about it).

    Examples
    --------
    >>> prg = build_program("__kernel void twice(__global float *x) { x[0] *= 2; }", from_text=True)
    >>> get_kernel(prg, "twice") is get_kernel(prg, "twice")   # made once, then reused
    True
    """
    import pyopencl as cl

    key = (id(program), name)
    k = _kernels.get(key)
    if k is None:
        k = _kernels[key] = cl.Kernel(program, name)
    return k


def _same_arg(a, b) -> bool:
    """Whether kernel argument ``a`` is what ``b`` was: the same buffer object, or a
    NumPy scalar of the same type and bytes (bytes: a NaN equals itself)."""
    if a is b:
        return True
    return isinstance(a, np.generic) and type(a) is type(b) and a.tobytes() == b.tobytes()


def enqueue_kept(kernel, queue, global_size, local_size, args):
    """``kernel(queue, global_size, local_size, *args)``, setting only the arguments
    that changed since this kernel object's last launch through here.

    A kernel keeps its arguments between launches (OpenCL), and PyOpenCL's call
    sets every one of them each time: 0.35 ms for the fused frame's 55, a frame
    that moves nothing. A kernel launched here must not be launched any other
    way (its kept arguments would be stale); launches hold one lock, so two
    threads cannot set each other's arguments between set and enqueue.
    Returns the launch's event.
    """
    import pyopencl as cl

    with _lock:
        last = _kept_args.get(id(kernel))
        if last is None or last[0] is not kernel or len(last[1]) != len(args):
            kernel.set_args(*args)
        else:
            for i, (a, b) in enumerate(zip(args, last[1])):
                if not _same_arg(a, b):
                    kernel.set_arg(i, a)
        _kept_args[id(kernel)] = (kernel, tuple(args))
        ev = cl.enqueue_nd_range_kernel(queue, kernel, global_size, local_size)
    for observe in launch_observers:
        observe(kernel, ev)
    return ev


def read_back(queue, pairs) -> None:
    """Make the device's writes to ``USE_HOST_PTR`` buffers visible in their host arrays,
    for ``(buffer, array)`` pairs, and wait for the queue.

    Each buffer is mapped without blocking; where the mapped pointer is the array's
    own (a CPU device: zero-copy) it is unmapped at once, so the kernel, the maps and
    the unmaps cost one wait (a blocking map per buffer cost ~0.15 ms more a frame);
    a device with its own memory is waited for and copied back.
    """
    import pyopencl as cl

    for b, a in pairs:
        view, _ = cl.enqueue_map_buffer(queue, b, cl.map_flags.READ, 0, a.shape, a.dtype, is_blocking=False)
        if view.__array_interface__["data"][0] != a.__array_interface__["data"][0]:
            queue.finish()
            a[...] = view  # a device with its own memory: copy back
        view.base.release(queue)
    queue.finish()


_kept_args: dict = {}
#: callables (kernel, event) told of each enqueue_kept launch (microbench.kernel_times)
launch_observers: list = []


_ARG = {"float": ("global const float* a{i}", "float x{i} = a{i}[i];"),
        "float3": ("global const float* a{i}", "float3 x{i} = vload3(i, a{i});")}


def _wrapper_source(fn) -> str:
    params, loads = [], []
    for i, (typ, _) in enumerate(fn.params):
        p, l = _ARG[typ]
        params.append(p.format(i=i))
        loads.append(l.format(i=i))
    call = f"{fn.name}({', '.join(f'x{i}' for i in range(len(fn.params)))})"
    store = f"out[i] = {call};" if fn.return_type == "float" else f"vstore3({call}, i, out);"
    return (read_source(fn.file) + f"\n__kernel void call_{fn.name}({', '.join(params)}, "
            f"global float* out, int n)\n{{\n    int i = get_global_id(0);\n    if (i >= n) return;\n    "
            + "\n    ".join(loads) + f"\n    {store}\n}}\n")


def call_function(name: str, *args, options: tuple[str, ...] = ()) -> np.ndarray:
    """Evaluate the device function ``name`` element-wise in float32 on the device.

    A thin test/benchmark launcher: it wraps the plain device function in a
    ``__kernel`` (PyOpenCL's test habit), broadcasts the arguments (``float``
    parameters take (N,), ``float3`` ones (N, 3)) and returns float32 results.

    Examples
    --------
    >>> d = call_function("D_ggx", [1.0, 0.8], [0.0, 0.36], [0.5, 0.5])   # float32, on the device
    >>> d.dtype.name
    'float32'
    >>> from pbrviz.brdf import D_ggx                 # the float64 twin agrees to float32 rounding
    >>> bool(np.allclose(d, D_ggx([1.0, 0.8], [0.0, 0.36], 0.5), rtol=1e-6))
    True
    >>> bool(np.isclose(d[0], 1 / (np.pi * 0.5**2)))    # the peak 1/(pi alpha^2)
    True
    """
    import pyopencl as cl

    fns = {f.name: f for f in device_functions()}
    if name not in fns:
        raise ValueError(f"no device function {name!r} in kernels/; known: {', '.join(sorted(fns))}")
    fn = fns[name]
    if not fn.scalar_signature:
        raise ValueError(f"{name} takes {fn.params}; call_function handles float/float3 only")
    if len(args) != len(fn.params):
        raise TypeError(f"{name} takes {len(fn.params)} arguments ({', '.join(p for _, p in fn.params)}), "
                        f"got {len(args)}")
    shapes = []
    arrs = [np.asarray(a, dtype=np.float32) for a in args]
    for a, (typ, _) in zip(arrs, fn.params):
        shapes.append(a.shape if typ == "float" else a.shape[:-1])
    n_shape = np.broadcast_shapes(*shapes)
    flat = []
    for a, (typ, _) in zip(arrs, fn.params):
        full = n_shape if typ == "float" else n_shape + (3,)
        flat.append(np.ascontiguousarray(np.broadcast_to(a, full), dtype=np.float32).ravel())
    n = int(np.prod(n_shape, dtype=np.int64))
    out_shape = n_shape if fn.return_type == "float" else n_shape + (3,)
    out = np.empty(out_shape, dtype=np.float32)
    if n == 0:
        return out
    prg = build_program(_wrapper_source(fn), options=tuple(options), from_text=True)
    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    bufs = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in flat]
    obuf = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    get_kernel(prg, f"call_{name}")(q, *linear_launch(n), *bufs, obuf, np.int32(n))
    cl.enqueue_copy(q, out, obuf)
    return out
