"""Element-wise launches of the device functions of ``kernels/texture.cl`` and
``kernels/uv.cl``, for tests and tools (the renderer does not call these).

:func:`call_texture_function` is :func:`pbrviz.cl.program.call_function` for
signatures with texel buffers, ints and float2 / float4 values: it wraps the
plain device function in a thin ``__kernel`` (PyOpenCL's test habit), gives
every pointer parameter its whole buffer (the same for every item) and every
value parameter one element per item, broadcast.

Examples
--------
>>> import numpy as np
>>> tex = np.zeros((2, 2, 4), np.float32); tex[0, 1] = 1.0
>>> call_texture_function("texture_bilinear", tex, 2, 2, 10497, 10497, [0.5], [0.5])  # doctest: +SKIP
array([[0.25, 0.25, 0.25, 0.25]], dtype=float32)
"""

from __future__ import annotations

import numpy as np

from ..kernel_source import device_functions, read_source
from .device import get_context, get_queue
from .program import build_program, get_kernel, linear_launch

__all__ = ["call_texture_function"]

#: value type -> (NumPy dtype, components)
_VALUES = {"float": (np.float32, 1), "float2": (np.float32, 2), "float3": (np.float32, 3),
           "float4": (np.float32, 4), "int": (np.int32, 1)}
_FILES = ("texture.cl", "uv.cl")


def _pointee(typ: str) -> str:
    """'global const float4 *' -> 'float4'."""
    return [t for t in typ.replace("*", " ").split() if t not in ("global", "__global", "const")][0]


def _wrapper_source(fn) -> str:
    params, loads, args = [], [], []
    for i, (typ, _) in enumerate(fn.params):
        if "*" in typ:
            params.append(f"global const {_pointee(typ)}* a{i}")
            args.append(f"a{i}")
            continue
        dt, k = _VALUES[typ]
        scalar = "int" if dt is np.int32 else "float"
        params.append(f"global const {scalar}* a{i}")
        loads.append(f"{typ} x{i} = a{i}[i];" if k == 1 else f"{typ} x{i} = vload{k}(i, a{i});")
        args.append(f"x{i}")
    dt, k = _VALUES[fn.return_type]
    out_t = "int" if dt is np.int32 else "float"
    call = f"{fn.name}({', '.join(args)})"
    store = f"out[i] = {call};" if k == 1 else f"vstore{k}({call}, i, out);"
    return (read_source(fn.file) + f"\n__kernel void call_{fn.name}({', '.join(params)}, "
            f"global {out_t}* out, int n)\n{{\n    int i = get_global_id(0);\n    if (i >= n) return;\n    "
            + "\n    ".join(loads) + f"\n    {store}\n}}\n")


def call_texture_function(name: str, *args) -> np.ndarray:
    """Evaluate the device function ``name`` of texture.cl / uv.cl in float32 on the device.

    Pointer parameters take a whole array (texels as (..., 4) float32, level
    tables as int32); value parameters take arrays broadcast against each
    other: ``float`` / ``int`` (N,), ``floatK`` (N, K). Returns (N,) or (N, K)
    (float32, or int32 for an int result).
    Examples
    --------
    >>> call_texture_function("texel_wrap", np.array([-1, 0, 4, 5], np.int32), 4, 10497).tolist()
    [3, 0, 0, 1]

    10497 is glTF's REPEAT: indices wrap modulo the width 4.
    """
    import pyopencl as cl

    fns = {f.name: f for f in device_functions() if f.file in _FILES}
    if name not in fns:
        raise ValueError(f"no device function {name!r} in {' / '.join(_FILES)}; known: {', '.join(sorted(fns))}")
    fn = fns[name]
    if len(args) != len(fn.params):
        raise TypeError(f"{name} takes {len(fn.params)} arguments "
                        f"({', '.join(p for _, p in fn.params)}), got {len(args)}")
    shapes, values = [], []
    for a, (typ, _) in zip(args, fn.params):
        if "*" in typ:
            continue
        dt, k = _VALUES[typ]
        arr = np.asarray(a, dtype=dt)
        values.append((arr, typ))
        shapes.append(arr.shape if k == 1 else arr.shape[:-1])
    n_shape = np.broadcast_shapes(*shapes) if shapes else ()
    n = int(np.prod(n_shape, dtype=np.int64))
    dt, k = _VALUES[fn.return_type]
    out = np.empty(n_shape if k == 1 else n_shape + (k,), dtype=dt)
    if n == 0:
        return out
    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    bufs, vi = [], 0
    for a, (typ, _) in zip(args, fn.params):
        if "*" in typ:
            base = np.int32 if _pointee(typ) == "int" else np.float32
            host = np.ascontiguousarray(a, dtype=base).reshape(-1)
            bufs.append(cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=host if host.size else
                                  np.zeros(1, base)))
            continue
        arr, vt = values[vi]
        vi += 1
        vdt, vk = _VALUES[vt]
        full = n_shape if vk == 1 else n_shape + (vk,)
        host = np.ascontiguousarray(np.broadcast_to(arr, full), dtype=vdt).reshape(-1)
        bufs.append(cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=host))
    obuf = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    prg = build_program(_wrapper_source(fn), from_text=True)
    get_kernel(prg, f"call_{name}")(q, *linear_launch(n), *bufs, obuf, np.int32(n))
    cl.enqueue_copy(q, out, obuf)
    return out
