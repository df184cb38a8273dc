"""The OpenCL runtime: build errors carry the compiler log; call_function checks
its arguments; programs are cached in-process."""

from __future__ import annotations

import numpy as np
import pytest

from pbrviz.cl import KernelBuildError, build_program, call_function
from pbrviz.cl.program import build_stats


def test_build_failure_raises_with_compiler_log():
    src = "__kernel void broken(global float* x) { x[0] = 1.0f +; }\n"
    with pytest.raises(KernelBuildError) as e:
        build_program(src, from_text=True)
    msg = str(e.value)
    assert "OpenCL build of <text> failed" in msg
    assert "error" in msg.lower()          # the compiler's diagnostic is in the message
    assert "expected expression" in msg or "broken" in msg or "1.0f +" in msg, msg
    assert isinstance(e.value, RuntimeError)


def test_missing_define_is_a_build_error_with_log():
    """common.h refuses to build without the guard defines (pbrviz/constants.py); the
    #error text reaches the user through KernelBuildError."""
    with pytest.raises(KernelBuildError, match="guard defines"):
        build_program('#undef PBRVIZ_ALPHA_MIN\n#include "common.h"\n__kernel void k() {}\n',
                      from_text=True)


def test_programs_are_cached_in_process():
    src = "__kernel void ok(global float* x) { x[get_global_id(0)] = 2.0f; }\n"
    a = build_program(src, from_text=True)
    n = build_stats["builds"]
    b = build_program(src, from_text=True)
    assert a is b and build_stats["builds"] == n


def test_call_function_argument_checks():
    with pytest.raises(ValueError, match="no device function 'nope'"):
        call_function("nope", [1.0])
    with pytest.raises(TypeError, match=r"D_ggx takes 3 arguments \(cos_h, sin2_h, alpha\), got 2"):
        call_function("D_ggx", [1.0], [0.0])
    with pytest.raises(ValueError, match="float/float3 only"):
        call_function("eval_model", [[0, 0, 1]], [[0, 0, 1]], [[0, 0, 1]], [0], [0], [0], [0])
    out = call_function("D_ggx", np.ones((2, 3)), 0.0, 0.5)   # broadcasting, shape kept
    assert out.shape == (2, 3) and out.dtype == np.float32
    assert call_function("D_ggx", [], [], []).shape == (0,)


def test_every_launch_has_a_fixed_local_size():
    """PoCL compiles a work-group function per kernel and local size it meets; a launch
    that leaves the local size to the driver gets one chosen from its item count, so each
    new count is a compile (~0.35 s; a cold suite met 433 local sizes of eval_brdf_kernel)
    and a prime count gets local size 1. Every launch in pbrviz/cl passes one of the fixed
    sizes of pbrviz.cl.program (linear_launch / grid_launch) or its own constant; only the
    bench's device probes (microbench.py) time the driver's own choice."""
    import re
    from pathlib import Path

    import pbrviz.cl

    root = Path(pbrviz.cl.__file__).parent
    driver_choice = re.compile(r"\(\s*(?:q|queue|get_queue\(\))\s*,\s*\([^()]*(?:\([^()]*\)[^()]*)*\)\s*,\s*None\b")
    offenders = [f"{p.name}:{s.count(chr(10), 0, m.start()) + 1}"
                 for p in sorted(root.glob("*.py")) if p.name != "microbench.py"
                 for s in [p.read_text()] for m in driver_choice.finditer(s)]
    assert not offenders, offenders
    # the pattern does find a driver-chosen launch (microbench keeps them on purpose)
    assert driver_choice.search((root / "microbench.py").read_text())


def test_enqueue_kept_sets_what_changed_and_only_that():
    # expected: out = a * x + y element-wise, for whatever a, x, y the last launch named
    import pyopencl as cl

    from pbrviz.cl.device import get_context, get_queue
    from pbrviz.cl.program import enqueue_kept, get_kernel, linear_launch

    src = ("__kernel void axpy(float a, global const float* x, global const float* y, global float* out)"
           "{ int i = get_global_id(0); out[i] = a * x[i] + y[i]; }")
    k = get_kernel(build_program(src, from_text=True), "axpy")
    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    n = 64
    xs = [np.arange(n, dtype=np.float32), np.full(n, 2.0, np.float32)]
    bx = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=v) for v in xs]
    y = np.ones(n, np.float32)
    by = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=y)
    out = np.empty(n, np.float32)
    bo = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    set_calls = []
    orig = cl.Kernel.set_arg

    def spy(self, i, v):
        set_calls.append(i)
        return orig(self, i, v)

    cl.Kernel.set_arg = spy
    try:
        # (a, which x, the arguments set then): the first launch sets all of them (set_args)
        for a, xi, want in ((2.0, 0, None), (2.0, 0, []), (3.0, 0, [0]), (3.0, 1, [1]),
                            (float("nan"), 1, [0]), (float("nan"), 1, [])):   # NaN: the same bytes
            set_calls.clear()
            enqueue_kept(k, q, *linear_launch(n), (np.float32(a), bx[xi], by, bo))
            cl.enqueue_copy(q, out, bo)
            np.testing.assert_array_equal(out, np.float32(a) * xs[xi] + y)
            if want is not None:
                assert set_calls == want, (a, xi)
    finally:
        cl.Kernel.set_arg = orig
