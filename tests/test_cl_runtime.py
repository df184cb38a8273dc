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
    """common.h refuses to build without the guard defines (DESIGN rule 2); the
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
